# d2deltad in the container image (deploy/Containerfile, compose.yaml). The
# full list of keys, with defaults: deploy/config/d2deltad.yaml and
# docs/configuration.md. Mount your own over /etc/d2delta/d2deltad.yaml.

# Inside the container, 0.0.0.0: the port is published by the container
# runtime. Plaintext gRPC lets anyone who reaches the port move the robot, so
# it needs the explicit allowance; publish the port on the cell network only
# behind the cell PC's firewall (docs/deploy.md).
listen_address: 0.0.0.0:50051
allow_plaintext_non_loopback: true
backend: sim                      # sim | modbus (docs/backends.md)
log_level: info
state_dir: /var/lib/d2delta       # the volume: calibrations, taught points

motion:
  realtime_priority: 50           # SCHED_FIFO; needs cap_add SYS_NICE and an
                                  # rtprio ulimit (compose.yaml)
