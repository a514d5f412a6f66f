"""d2delta.aio.Robot: the sync Robot's calls, awaited, on grpc.aio. Every
request is built by the same *_ops functions as the sync client's."""

import math
from typing import Any, AsyncIterator, List, Optional, Tuple

import grpc
import grpc.aio
import numpy.typing as npt

from d2delta.v1 import kinematics_service_pb2 as _k
from d2delta.v1 import robot_service_pb2 as _r
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2 as _w

from .. import _kinematics_ops as ops
from .. import _ops
from .._channel import settings, with_token
from .._chunk_feed import ChunkFeed, Chunks
from .._client import Robot as SyncRobot
from .._kinematics_ops import FkBatch, IkBatch, WorkspaceGrid
from .._ops import Margins, Point
from ._base import docs_from
from ._calibration import CalibrationMixin
from ._cell import CellMixin
from ._jog import JogMixin
from ._motion import MotionMixin


@docs_from(SyncRobot)
class Robot(MotionMixin, JogMixin, CalibrationMixin, CellMixin):
    """An asyncio connection to d2deltad: `async with
    d2delta.aio.connect() as robot:`. The same calls as d2delta.Robot,
    awaited; streams (stream_ik, watch, follow, watch_calibration) are
    async iterators; lease() and jog() are async context managers."""

    async def __aenter__(self) -> "Robot":
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def close(self) -> None:
        """Releases a held lease and closes the channel."""
        self._closing = True
        if self._lease is not None:
            await self._lease.release()
        await self._channel.close()

    async def info(self) -> _r.GetRobotInfoResponse:
        return await self._run(ops.info())

    async def health(self, service: str = "") -> str:
        raw: bytes = await self._call(self._channel.unary_unary(
            _ops.HEALTH_METHOD, request_serializer=_ops.raw_bytes,
            response_deserializer=_ops.raw_bytes), _ops.health_request(service))
        return _ops.health_status(raw)

    async def fk(self, theta1_rad: float, theta4_rad: float,
                 assembly_mode: Optional[str] = None) -> types.Configuration:
        return (await self.forward_kinematics(theta1_rad, theta4_rad,
                                              assembly_mode)).configuration

    async def forward_kinematics(self, theta1_rad: float, theta4_rad: float,
                                 assembly_mode: Optional[str] = None
                                 ) -> _k.ForwardKinematicsResponse:
        return await self._run(ops.forward_kinematics(theta1_rad, theta4_rad,
                                                      assembly_mode))

    async def ik(self, x_mm: float, y_mm: float) -> types.JointAngles:
        return (await self._run(ops.ik(x_mm, y_mm, None, None))).joints

    async def ik_mode(self, x_mm: float, y_mm: float, left: str, right: str
                      ) -> _k.IkSolution:
        return await self._run(ops.ik(x_mm, y_mm, left, right))

    async def ik_all(self, x_mm: float, y_mm: float) -> List[_k.IkSolution]:
        return await self._run(ops.ik_all(x_mm, y_mm))

    async def jacobian(self, theta1_rad: float, theta4_rad: float, *,
                       margins: Optional[Margins] = None
                       ) -> _k.ComputeJacobianResponse:
        return await self._run(ops.jacobian(theta1_rad, theta4_rad, margins))

    async def forward_motion(self, joint_motion: types.JointMotion
                             ) -> types.ToolMotion:
        return await self._run(ops.forward_motion(joint_motion))

    async def inverse_motion(self, tool_motion: types.ToolMotion
                             ) -> types.JointMotion:
        return await self._run(ops.inverse_motion(tool_motion))

    async def batch_ik(self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
                       ) -> IkBatch:
        return await self._run(ops.batch_ik(x_mm, y_mm))

    async def batch_fk(self, theta1_rad: npt.ArrayLike,
                       theta4_rad: npt.ArrayLike) -> FkBatch:
        return await self._run(ops.batch_fk(theta1_rad, theta4_rad))

    async def stream_ik(self, chunks: Chunks, *,
                        timeout_s: Optional[float] = None
                        ) -> AsyncIterator[IkBatch]:
        """IK over one stream: `chunks` (an iterable or async iterable of
        (x_mm, y_mm) arrays); yields an IkBatch per chunk, in order. No
        total timeout unless timeout_s. A bad chunk: as d2delta.Robot's."""
        feed = ChunkFeed()
        async for r in self._stream(self._stubs.kin.StreamInverseKinematics,
                                    feed.async_requests(chunks), timeout_s):
            yield ops.ik_batch(r)
        feed.raise_error()

    async def reach(self, x_mm: float, y_mm: float, *,
                    margins: Optional[Margins] = None
                    ) -> _w.CheckReachabilityResponse:
        return await self._run(ops.reach(x_mm, y_mm, margins))

    async def workspace_boundary(self, vertex_spacing_mm: float = 0.0, *,
                                 ignore_margins: bool = False,
                                 margins: Optional[Margins] = None
                                 ) -> _w.GetWorkspaceBoundaryResponse:
        return await self._run(ops.workspace_boundary(
            vertex_spacing_mm, ignore_margins, margins))

    async def workspace_extremes(self) -> List[_w.CornerExtreme]:
        return await self._run(ops.workspace_extremes())

    async def inscribed_rectangle(self, cell_mm: float = 0.0, *,
                                  margins: Optional[Margins] = None
                                  ) -> _w.GetInscribedRectangleResponse:
        return await self._run(ops.inscribed_rectangle(cell_mm, margins))

    async def sample_workspace_grid(
            self, region: Tuple[float, float, float, float], cell_mm: float,
            *, margins: Optional[Margins] = None) -> WorkspaceGrid:
        return await self._run(ops.sample_workspace_grid(region, cell_mm,
                                                         margins))

    async def check_segment(self, start: Point, end: Point, *,
                            margins: Optional[Margins] = None
                            ) -> _w.PathCheckResult:
        return await self._run(ops.check_segment(start, end, margins))

    async def check_arc(self, center: Point, radius_mm: float,
                        start_angle_rad: float = 0.0,
                        sweep_rad: float = 2 * math.pi, *,
                        margins: Optional[Margins] = None
                        ) -> _w.PathCheckResult:
        return await self._run(ops.check_arc(center, radius_mm,
                                             start_angle_rad, sweep_rad,
                                             margins))


class _BearerToken(grpc.aio.UnaryUnaryClientInterceptor,
                   grpc.aio.UnaryStreamClientInterceptor,
                   grpc.aio.StreamUnaryClientInterceptor,
                   grpc.aio.StreamStreamClientInterceptor):
    """The sync client's token interceptor for grpc.aio."""

    def __init__(self, token: str) -> None:
        self._token = token

    def _details(self, details: Any) -> Any:
        d = with_token(details, self._token)
        return grpc.aio.ClientCallDetails(d.method, d.timeout, d.metadata,
                                          d.credentials, d.wait_for_ready)

    async def intercept_unary_unary(self, continuation: Any, details: Any,
                                    request: Any) -> Any:
        return await continuation(self._details(details), request)

    async def intercept_unary_stream(self, continuation: Any, details: Any,
                                     request: Any) -> Any:
        return await continuation(self._details(details), request)

    async def intercept_stream_unary(self, continuation: Any, details: Any,
                                     requests: Any) -> Any:
        return await continuation(self._details(details), requests)

    async def intercept_stream_stream(self, continuation: Any, details: Any,
                                      requests: Any) -> Any:
        return await continuation(self._details(details), requests)


def connect(target: Optional[str] = None, timeout: float = 10.0, *,
            token: Optional[str] = None, tls: Optional[bool] = None,
            tls_ca: Optional[str] = None, tls_cert: Optional[str] = None,
            tls_key: Optional[str] = None,
            tls_server_name: Optional[str] = None) -> Robot:
    """As d2delta.connect() (the same arguments and environment variables),
    for asyncio: call it inside a running loop; `async with` closes it."""
    s = settings(target, token, tls, tls_ca, tls_cert, tls_key,
                 tls_server_name)
    interceptors = [_BearerToken(s.token)] if s.token else None
    if s.credentials is not None:
        channel = grpc.aio.secure_channel(s.target, s.credentials, s.options,
                                          interceptors=interceptors)
    else:
        channel = grpc.aio.insecure_channel(s.target, s.options,
                                            interceptors=interceptors)
    return Robot(channel, timeout)
