"""What the sync and the asyncio client share: a call described as data.

Each public call is built once, as a Unary (which stub method, the request,
how to shape the answer) by the functions of _kinematics_ops, _motion_ops,
_cell_ops and _calibration_ops; d2delta.Robot runs it with a blocking call,
d2delta.aio.Robot awaits it. So the two clients differ only in how they
wait, never in what they send or return.
"""

from dataclasses import dataclass
from typing import Any, Callable, Generic, Optional, Tuple, TypeVar

from google.protobuf import duration_pb2
from google.protobuf.message import Message

from d2delta.v1 import calibration_service_pb2_grpc as _cag
from d2delta.v1 import cell_service_pb2_grpc as _ceg
from d2delta.v1 import debug_service_pb2_grpc as _dg
from d2delta.v1 import kinematics_service_pb2_grpc as _kg
from d2delta.v1 import motion_service_pb2_grpc as _mg
from d2delta.v1 import robot_service_pb2_grpc as _rg
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2_grpc as _wg

T = TypeVar("T")

#: Singularity margins (type1_rad, type2_rad); None in either: the server's
#: default for that one.
Margins = Tuple[Optional[float], Optional[float]]
#: A point (x_mm, y_mm).
Point = Tuple[float, float]


@dataclass(frozen=True)
class Unary(Generic[T]):
    """One unary call: `service` names a Stubs attribute, `method` the RPC,
    `shape` turns the response into what the wrapper returns."""
    service: str
    method: str
    request: Message
    shape: Callable[[Any], T]


class Stubs:
    """The generated stubs of every service on one channel (a grpc.Channel
    or a grpc.aio.Channel: the generated classes serve both)."""

    def __init__(self, channel: Any) -> None:
        self.robot = _rg.RobotServiceStub(channel)
        self.kin = _kg.KinematicsServiceStub(channel)
        self.ws = _wg.WorkspaceServiceStub(channel)
        self.motion = _mg.MotionServiceStub(channel)
        self.debug = _dg.DebugServiceStub(channel)
        self.calibration = _cag.CalibrationServiceStub(channel)
        self.cell = _ceg.CellServiceStub(channel)

    def method(self, op: "Unary[Any]") -> Any:
        return getattr(getattr(self, op.service), op.method)


def duration(seconds: float) -> duration_pb2.Duration:
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(round(seconds * 1e9)))
    return d


def tool_point(p: Point) -> types.ToolPoint:
    return types.ToolPoint(x_mm=p[0], y_mm=p[1])


def margins(m: Optional[Margins]) -> Optional[types.SingularityMargins]:
    """SingularityMargins from (type1_rad, type2_rad); None: unset."""
    if m is None:
        return None
    out = types.SingularityMargins()
    if m[0] is not None:
        out.type1_rad = m[0]
    if m[1] is not None:
        out.type2_rad = m[1]
    return out


def identity(response: T) -> T:
    return response


# --- grpc.health.v1 (not one of our services; no generated stub needed) -----
HEALTH_METHOD = "/grpc.health.v1.Health/Check"
_SERVING = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING",
            3: "SERVICE_UNKNOWN"}


def health_request(service: str) -> bytes:
    """HealthCheckRequest { string service = 1; } by hand."""
    data = service.encode()
    return bytes([0x0A, len(data)]) + data if data else b""


def health_status(raw: bytes) -> str:
    """HealthCheckResponse { ServingStatus status = 1; } as a varint."""
    status = raw[1] if len(raw) >= 2 and raw[0] == 0x08 else 0
    return _SERVING.get(status, "UNKNOWN")


def raw_bytes(b: bytes) -> bytes:
    return b
