# d2delta on the cell PC (docs/deploy.md):
#   podman-compose -f deploy/compose.yaml up -d     (or docker compose)
# The image: podman build --format docker -f deploy/Containerfile \
#   -t localhost/d2delta:latest .
services:
  d2deltad:
    image: localhost/d2delta:latest
    build:
      context: ..
      dockerfile: deploy/Containerfile
    restart: unless-stopped
    # The API over TLS with tokens (docs/security.md). On the host's
    # loopback here; for the cell network write "${D2DELTA_PORT}:50051" or
    # the PC's address. Host ports from the environment (or .env): D2DELTA_PORT
    # (default 50051), D2DELTA_METRICS_PORT (9464, GET /metrics),
    # D2DELTA_HTTP_PORT (8080: the HMI and HTTP/JSON, HTTPS with the tls
    # below; docs/hmi.md).
    ports:
      - "127.0.0.1:${D2DELTA_PORT:-50051}:50051"
      - "127.0.0.1:${D2DELTA_METRICS_PORT:-9464}:9464"
      - "127.0.0.1:${D2DELTA_HTTP_PORT:-8080}:8080"
    volumes:
      - d2delta-state:/var/lib/d2delta
      - ./config/d2deltad-container.yaml:/etc/d2delta/d2deltad.yaml:ro
      # server.pem, server.key (readable by the image's user d2delta) and
      # ca.pem (the health check); and the tokens file. D2DELTA_TLS_DIR and
      # D2DELTA_TOKENS_FILE override the places.
      - ${D2DELTA_TLS_DIR:-./tls}:/etc/d2delta/tls:ro
      - ${D2DELTA_TOKENS_FILE:-./tokens.yaml}:/etc/d2delta/tokens.yaml:ro
    # Real-time priority for the control loop, as the non-root user: the
    # server reports in GetRobotInfo and RobotState whether it got it.
    cap_add:
      - SYS_NICE
    ulimits:
      rtprio: 99
    # SIGTERM: category 1 stop, drives off, exit within 3 s.
    stop_signal: SIGTERM
    stop_grace_period: 10s
    # A real backend (backend: modbus in the config):
    # - Modbus RTU: the serial adapter, and the group that may open it.
    #   devices:
    #     - /dev/ttyUSB0:/dev/ttyUSB0
    #   group_add:
    #     - dialout
    # - Modbus TCP: the drives' network. Either publish nothing and use the
    #   host's network (TLS as above; metrics then on the host's 9464),
    #     network_mode: host
    #   or keep the bridge and route the drives' subnet to it.

volumes:
  d2delta-state:
