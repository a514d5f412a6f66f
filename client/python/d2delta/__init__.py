"""Python client of d2deltad, the D2 robot motion-control server.

    import d2delta
    with d2delta.connect("127.0.0.1:50051") as robot:
        pose = robot.fk(0.2, -0.1)          # d2delta.v1.Configuration
        print(pose.tool.x_mm, pose.tool.y_mm)
        q = robot.ik(10, -150)              # d2delta.v1.JointAngles

Units are mm, rad and s everywhere; messages are the generated protobuf
classes of d2delta.v1 (field names carry units), typed (.pyi; the package
has py.typed). connect() defaults as d2ctl: D2DELTA_TARGET, else
127.0.0.1:50051; D2DELTA_TOKEN; D2DELTA_TLS_* (docs/security.md).

Errors: every failed call raises a D2DeltaError subclass chosen by the
server's reason (docs/api.md "Errors"): LeaseError / LeaseLostError,
NotEnabledError, FaultError, StateError, OutOfRangeError and
BeyondReachError (with `field`, `value`, `limit`), NotFoundError,
ConnectionLostError (UNAVAILABLE), MotionFailedError (a move or wait()
whose motion did not succeed: `.status`, `.outcome`), ... Each keeps
`code`, `message`, `reason` (a d2delta.ErrorReason, a str enum), `field`
and `metadata`.

Motion: `with robot.lease("me"): robot.enable(); robot.move_line(10, -150)`
(_motion.py: move_joints/line/arc/circle/path, plan, stop, wait, watch,
follow, record, record_csv). A lease whose heartbeat fails raises
LeaseLostError on the next call that uses it and calls
`robot.lease(..., on_lost=callback)`.

Batch calls (batch_ik, batch_fk, stream_ik, sample_workspace_grid) take
lists or numpy arrays and return numpy arrays (float64; statuses int32).

Operating: `with robot.jog() as jog: jog.set(0.5, 0)` moves by hand
(Cartesian by default, as d2ctl; the server's deadman stops it only when
this process dies or stalls, so end it with `with` or try/finally),
`robot.set_speed_override(25)` slows programmed motions (_jog.py).

Cell: taught points, work frames and the tool offset (_cell.py). asyncio:
d2delta.aio.connect() gives the same calls, awaited. `d2delta.tracking(record)`
gives the tracking error of a record (_tracking.py).
"""
from ._client import Robot, connect
from ._errors import (AuthenticationError, BeyondReachError,
                      CalibrationError, CallCancelledError,
                      ConnectionLostError, D2DeltaError, DeadlineError,
                      ErrorReason, FaultError, InternalError,
                      InterruptedCallError, LeaseError, LeaseLostError,
                      MotionFailedError, NameTakenError, NotEnabledError,
                      NotFoundError, NotSupportedError, OutOfRangeError,
                      PermissionDeniedError, RequestError, ResourceError,
                      StateError, error_class)
from ._jog import Jog
from ._kinematics_ops import FkBatch, IkBatch, WorkspaceGrid
from ._lease import Lease
from ._motion_ops import RECORD_CSV_COLUMNS
from ._tracking import TrackingReport, tracking
from ._version import __version__

__all__ = [
    "AuthenticationError", "BeyondReachError", "CalibrationError",
    "CallCancelledError", "ConnectionLostError", "D2DeltaError",
    "DeadlineError", "ErrorReason", "FaultError", "FkBatch", "IkBatch",
    "InternalError", "InterruptedCallError", "Jog", "Lease", "LeaseError",
    "LeaseLostError", "MotionFailedError", "NameTakenError",
    "NotEnabledError", "NotFoundError", "NotSupportedError",
    "OutOfRangeError", "PermissionDeniedError", "RECORD_CSV_COLUMNS",
    "RequestError", "ResourceError", "Robot", "StateError",
    "TrackingReport", "WorkspaceGrid", "__version__", "connect",
    "error_class", "tracking"]
