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
    # Until TLS exists (issue 9) the API is plaintext: publish it on loopback
    # only, or on the cell network behind the PC's firewall. The host port
    # is D2DELTA_PORT from the environment (or .env), default 50051.
    ports:
      - "127.0.0.1:${D2DELTA_PORT:-50051}:50051"
    volumes:
      - d2delta-state:/var/lib/d2delta
      - ./config/d2deltad-container.yaml:/etc/d2delta/d2deltad.yaml:ro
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
    #   host's network (then listen_address 127.0.0.1:50051 or the allowance),
    #     network_mode: host
    #   or keep the bridge and route the drives' subnet to it.

volumes:
  d2delta-state:
