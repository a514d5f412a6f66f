"""Python client of d2deltad, the D2 robot motion-control server.

    import d2delta
    with d2delta.connect("127.0.0.1:50051") as robot:
        pose = robot.fk(0.2, -0.1)          # d2delta.v1.Configuration
        print(pose.tool.x_mm, pose.tool.y_mm)
        q = robot.ik(10, -150)              # d2delta.v1.JointAngles

Units are mm and rad; messages are the generated protobuf classes of
d2delta.v1 (field names carry units). Every failed call raises D2DeltaError,
which carries the gRPC status code, the message, and the server's ErrorInfo:
`error.reason` is a d2delta.ErrorReason (LEASE_HELD, NOT_ENABLED, ...; a str
enum), `error.metadata` the facts (holder, motion_id, value, limit)


Motion: `with robot.lease("me"): robot.enable(); robot.move_line(10, -150)`
(see _motion.py for the whole set: move_joints/line/arc/circle/path, plan,
stop, wait, watch, record, record_csv). `d2delta.tracking(record)` gives
the tracking error of a record, on the cycles that ran on time and over all
(see _tracking.py).

Operating: `with robot.jog("cartesian") as jog: jog.set(0.5, 0)` moves by
hand (deadman: the stream must stay alive), `robot.set_speed_override(25)`
slows programmed motions (see _jog.py).

Security: `d2delta.connect(target, token=..., tls_ca="ca.pem")` (or the
D2DELTA_TOKEN / D2DELTA_TLS_* environment variables) for a server with TLS
and tokens (docs/security.md).

Cell: taught points, work frames and the tool offset (see _cell.py):
`robot.teach("home")`, `robot.set_frame("tray", 10, -160, 0.5)`,
`robot.move_line(5, 2, frame="tray")`, `robot.move_joints(point="home")`.
"""
from ._client import D2DeltaError, Robot, connect
from ._errors import ErrorReason
from ._jog import Jog
from ._motion import RECORD_CSV_COLUMNS, Lease
from ._tracking import TrackingReport, tracking

__all__ = ["D2DeltaError", "ErrorReason", "Jog", "Lease", "RECORD_CSV_COLUMNS", "Robot",
           "TrackingReport", "connect", "tracking"]
from ._version import __version__  # the repository's VERSION (CMake)
