# d2deltad configuration (schema: proto/d2delta/config/v1/server_config.proto,
# every key documented in docs/configuration.md). Unknown keys are errors.
# Units: mm, rad. Every key is optional; shown here with its default.

listen_address: 127.0.0.1:50051   # host:port; port 0 picks a free port
allow_plaintext_non_loopback: false  # plaintext only on loopback unless true
http:                             # HTTP/JSON (Connect) and the HMI (docs/http.md)
  listen_address: 127.0.0.1:8080  # plaintext on loopback only; with tls: HTTPS
backend: sim                      # hardware backend: sim or modbus (docs/backends.md)
log_level: info                   # debug (one line per call), info, warning, error
state_dir: /var/lib/d2delta       # written by the server; geometry.json there
                                  # (an applied calibration) overrides `geometry`

geometry:                         # the paper's fitted geometry
  l1_mm: 57.927                   # left active arm AF
  l2_mm: 151.744                  # left distal link FE
  l3_mm: 151.744                  # right distal link CD
  l4_mm: 57.927                   # right active arm BC
  l5_mm: 71.112                   # base bar AB (only L5 - L6 is observable)
  l6_mm: 40.0                     # end-effector bar ED
  limits:                         # joint coordinates, inclusive
    theta1_min_rad: -1.5707963267948966
    theta1_max_rad: 0.7853981633974483
    theta4_min_rad: -0.7853981633974483
    theta4_max_rad: 1.5707963267948966
  theta1_offset_rad: 0.0          # calibrated zero offsets: theta = joint + offset
  theta4_offset_rad: 0.0
  assembly_mode: ASSEMBLY_MODE_DOWN
  working_mode:
    left: ELBOW_MODE_OUT
    right: ELBOW_MODE_OUT

default_margins:                  # used when a request leaves margins unset
  type1_rad: 0.05
  type2_rad: 0.10

limits:
  max_batch_points: 100000        # points per batch call / stream message
  max_receive_message_bytes: 8388608
  max_send_message_bytes: 33554432
  max_grid_cells: 1000000

motion:                           # docs/motion.md
  cycle_hz: 1000                  # control loop rate
  following_error_rad: 0.02       # |measured - commanded| per joint -> FAULT
  realtime_priority: 50           # SCHED_FIFO (needs CAP_SYS_NICE); 0: off
  lease_ttl: 0.5s                 # lease lapses without a heartbeat
  limits:                         # ceiling of every motion request
    tool_speed_mm_per_s: 250
    tool_acceleration_mm_per_s2: 2500
    tool_jerk_mm_per_s3: 50000
    joint_velocity_rad_per_s: 4
    joint_acceleration_rad_per_s2: 60
    joint_jerk_rad_per_s3: 1500
  records_kept: 16                # execution records of the last motions
  record_max_samples: 120000      # per record (2 min at 1 kHz)
  # debug_service: true           # fault injection; default on with sim only
  jog:
    timeout: 0.2s                 # deadman: longest gap between jog commands
    speed_fraction: 0.1           # jog limits: 10 % of the limits above
  speed_override_max_rate_per_s: 5          # override ramp of a running motion
  speed_override_max_rate_change_per_s2: 50

sim:                              # the simulated robot (backend: sim)
  natural_frequency_hz: 30
  damping_ratio: 0.9
  max_velocity_rad_per_s: 6
  max_acceleration_rad_per_s2: 200
  counts_per_revolution: 131072
  position_noise_rad: 0
  velocity_noise_rad_per_s: 0
  latency: 0s
