# d2deltad on two fake CiA 402 drives over loopback Modbus TCP: the whole
# real-hardware path without hardware (docs/backends.md).
#
#   build/bin/d2fakedrive --port 5020 --drives 2 &   # theta1 on :5020, theta4 on :5021
#   build/bin/d2deltad --config deploy/modbus-fake.yaml
#
# The fake drives start at 0 counts, i.e. theta_joint = (0, 0) rad.
listen_address: 127.0.0.1:50051
backend: modbus
state_dir: ./state-modbus-fake
log_level: info

modbus:
  transport: tcp
  theta1:
    host: 127.0.0.1
    port: 5020
    unit_id: 1
    counts_per_revolution: 131072
  theta4:
    host: 127.0.0.1
    port: 5021
    unit_id: 1
    counts_per_revolution: 131072
  registers:
    word_order: high_word_first   # d2fakedrive's default
  bus_cycle_hz: 250
  response_timeout: 0.02s
  stale_feedback: 0.05s
  watchdog: 0.1s
  # An emergency-stop button on theta1's digital inputs (0x60FD bit 16,
  # active low; the fake starts with it released): pressed, both drives
  # quick-stop and Enable is refused until it is released and reset.
  emergency_stop_input:
    drive: theta1
    bit: 16
    active_low: true

motion:
  # Feedback over a 250 Hz bus is one to two cycles old: allow for it
  # (docs/backends.md, "Following error and the bus rate").
  following_error_rad: 0.05
