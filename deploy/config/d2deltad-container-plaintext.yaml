# The container image without TLS or tokens, for a trial on a closed bench
# only: anyone who reaches the port can move the robot, hence the explicit
# allowance (docs/security.md). Select it with
#   podman run ... localhost/d2delta --config /etc/d2delta/d2deltad-plaintext.yaml
listen_address: 0.0.0.0:50051
allow_plaintext_non_loopback: true
http:
  listen_address: 0.0.0.0:8080
backend: sim
log_level: info
state_dir: /var/lib/d2delta
motion:
  realtime_priority: 50
