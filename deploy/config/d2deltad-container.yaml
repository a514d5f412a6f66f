# d2deltad in the container image (deploy/Containerfile, compose.yaml). The
# full list of keys, with defaults: deploy/config/d2deltad.yaml and
# docs/configuration.md. Mount your own over /etc/d2delta/d2deltad.yaml.
#
# TLS and tokens (docs/security.md): mount the server's certificate and key
# (and the CA, for the health check) at /etc/d2delta/tls/ and the tokens
# file at /etc/d2delta/tokens.yaml; compose.yaml does. Without them the
# server does not start, and says which file is missing. For a plaintext
# trial on a closed bench: d2deltad-container-plaintext.yaml.
listen_address: 0.0.0.0:50051     # inside the container; the runtime
                                  # publishes the port
tls:
  cert_file: /etc/d2delta/tls/server.pem
  key_file: /etc/d2delta/tls/server.key
auth:
  tokens_file: /etc/d2delta/tokens.yaml
http:                             # HTTPS (the tls above) for the HMI and HTTP/JSON
  listen_address: 0.0.0.0:8080    # compose publishes it on the host's loopback
backend: sim                      # sim | modbus (docs/backends.md)
log_level: info
state_dir: /var/lib/d2delta       # the volume: calibrations, taught points,
                                  # the audit trail
metrics:
  listen_address: 0.0.0.0:9464    # GET /metrics; compose publishes it on
                                  # the host's loopback

motion:
  realtime_priority: 50           # SCHED_FIFO; needs cap_add SYS_NICE and an
                                  # rtprio ulimit (compose.yaml)
