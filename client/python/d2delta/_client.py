"""d2delta.Robot, the sync client (see the package docstring), and
connect(). Robot info, kinematics and workspace live here; motion, jog,
cell and calibration calls come from the mixins of _motion.py, _jog.py,
_cell.py and _calibration.py. Requests are built by the *_ops modules,
which d2delta.aio shares."""

import math
from typing import Iterable, Iterator, List, Optional, Tuple

import numpy.typing as npt

from d2delta.v1 import kinematics_service_pb2 as _k
from d2delta.v1 import robot_service_pb2 as _r
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2 as _w

from . import _kinematics_ops as ops
from . import _ops
from ._calibration import CalibrationMixin
from ._cell import CellMixin
from ._channel import make_channel
from ._chunk_feed import ChunkFeed
from ._errors import D2DeltaError
from ._jog import JogMixin
from ._kinematics_ops import FkBatch, IkBatch, WorkspaceGrid
from ._motion import MotionMixin
from ._ops import Margins, Point

# Kept importable from here, where earlier releases defined it.
__all__ = ["D2DeltaError", "Robot", "connect"]


class Robot(MotionMixin, JogMixin, CalibrationMixin, CellMixin):
    """A connection to d2deltad. Use connect(); close() or use `with`.

    Unary calls have a per-call timeout (connect's `timeout`, s); streams
    (stream_ik, watch, follow, watch_calibration) have none unless given
    `timeout_s`. Units: mm, rad, s. Every failure raises a D2DeltaError
    subclass (d2delta._errors)."""

    def __enter__(self) -> "Robot":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Releases a held lease (stopping its heartbeat, which would
        otherwise renew on a closed channel) and closes the channel."""
        self._closing = True
        if self._lease is not None:
            self._lease.release()
        self._closable.close()

    # --- robot -----------------------------------------------------------
    def info(self) -> _r.GetRobotInfoResponse:
        """Geometry in use (mm, rad), limits, modes, margins, the server's
        version (`build.version`) and build."""
        return self._run(ops.info())

    def health(self, service: str = "") -> str:
        """'SERVING', 'NOT_SERVING', 'SERVICE_UNKNOWN' or 'UNKNOWN' of the
        server (or of one service, by its full name)."""
        raw: bytes = self._call(self._channel.unary_unary(
            _ops.HEALTH_METHOD, request_serializer=_ops.raw_bytes,
            response_deserializer=_ops.raw_bytes), _ops.health_request(service))
        return _ops.health_status(raw)

    # --- kinematics ------------------------------------------------------
    def fk(self, theta1_rad: float, theta4_rad: float,
           assembly_mode: Optional[str] = None) -> types.Configuration:
        """Forward kinematics of (theta1_rad, theta4_rad), rad: the whole
        Configuration (tool point and elbows, mm). assembly_mode: "down" or
        "up" (None: the configured one). Joint limits are not checked: see
        forward_kinematics()."""
        return self.forward_kinematics(theta1_rad, theta4_rad,
                                       assembly_mode).configuration

    def forward_kinematics(self, theta1_rad: float, theta4_rad: float,
                           assembly_mode: Optional[str] = None
                           ) -> _k.ForwardKinematicsResponse:
        """Like fk() (joints in rad, tool in mm), with `within_limits`
        (whether the joints lie inside their limits) and `limit_violation`
        (which joint, by how much in rad)."""
        return self._run(ops.forward_kinematics(theta1_rad, theta4_rad,
                                                assembly_mode))

    def ik(self, x_mm: float, y_mm: float) -> types.JointAngles:
        """Checked IK of the tool point (x_mm, y_mm), mm, in the configured
        modes: joint angles in rad (BeyondReachError, OutOfRangeError if it
        cannot be reached within the limits and modes)."""
        return self._run(ops.ik(x_mm, y_mm, None, None)).joints

    def ik_mode(self, x_mm: float, y_mm: float, left: str, right: str
                ) -> _k.IkSolution:
        """IK in one working mode, left and right elbow "out" or "in"; reach
        checked only (the solution's within_limits says the rest)."""
        return self._run(ops.ik(x_mm, y_mm, left, right))

    def ik_all(self, x_mm: float, y_mm: float) -> List[_k.IkSolution]:
        """All four working modes of the tool point (mm)."""
        return self._run(ops.ik_all(x_mm, y_mm))

    def jacobian(self, theta1_rad: float, theta4_rad: float, *,
                 margins: Optional[Margins] = None
                 ) -> _k.ComputeJacobianResponse:
        """Tool Jacobian (mm/rad), J_o (mm), J_q (mm^2/rad) and singularity
        measures at the joints (rad); margins (type1_rad, type2_rad) for
        the classification (None: the server's)."""
        return self._run(ops.jacobian(theta1_rad, theta4_rad, margins))

    def forward_motion(self, joint_motion: types.JointMotion
                       ) -> types.ToolMotion:
        """Joint position/rate/acceleration (rad, rad/s, rad/s^2) to the
        tool's (mm, mm/s, mm/s^2)."""
        return self._run(ops.forward_motion(joint_motion))

    def inverse_motion(self, tool_motion: types.ToolMotion
                       ) -> types.JointMotion:
        """Tool position/velocity/acceleration (mm, mm/s, mm/s^2) to the
        joints' (rad, rad/s, rad/s^2)."""
        return self._run(ops.inverse_motion(tool_motion))

    def batch_ik(self, x_mm: npt.ArrayLike, y_mm: npt.ArrayLike) -> IkBatch:
        """Checked IK of many points (lists or numpy arrays, mm): an
        IkBatch of numpy arrays (theta1_rad, theta4_rad: float64, rad;
        statuses: int32 PointStatus values)."""
        return self._run(ops.batch_ik(x_mm, y_mm))

    def batch_fk(self, theta1_rad: npt.ArrayLike, theta4_rad: npt.ArrayLike
                 ) -> FkBatch:
        """FK of many joint pairs (lists or numpy arrays, rad): an FkBatch
        of numpy arrays (x_mm, y_mm: float64; statuses: int32)."""
        return self._run(ops.batch_fk(theta1_rad, theta4_rad))

    def stream_ik(self, chunks: Iterable[Tuple[npt.ArrayLike, npt.ArrayLike]],
                  *, timeout_s: Optional[float] = None) -> Iterator[IkBatch]:
        """IK over one stream: `chunks` yields (x_mm, y_mm) arrays; yields
        an IkBatch per chunk, in order. No total timeout unless timeout_s.
        A chunk that is not a pair of one-dimensional arrays raises
        ValueError (naming x_mm or y_mm) after the answers to the chunks
        before it; an exception of `chunks` itself likewise."""
        feed = ChunkFeed()
        for r in self._stream(self._stubs.kin.StreamInverseKinematics,
                              feed.requests(chunks), timeout_s):
            yield ops.ik_batch(r)
        feed.raise_error()

    # --- workspace -------------------------------------------------------
    def reach(self, x_mm: float, y_mm: float, *,
              margins: Optional[Margins] = None
              ) -> _w.CheckReachabilityResponse:
        """Whether the tool point (mm) is reachable; if not, the first rule
        it breaks (`failure`) and by how much (`excess` in `excess_unit`)."""
        return self._run(ops.reach(x_mm, y_mm, margins))

    def workspace_boundary(self, vertex_spacing_mm: float = 0.0, *,
                           ignore_margins: bool = False,
                           margins: Optional[Margins] = None
                           ) -> _w.GetWorkspaceBoundaryResponse:
        """The boundary polygon (mm; vertices at most vertex_spacing_mm
        apart, 0: 1 mm), area_mm2 and bounding box. ignore_margins: the
        joint-limited workspace without the singularity margins; margins
        (type1_rad, type2_rad): other margins than the server's."""
        return self._run(ops.workspace_boundary(vertex_spacing_mm,
                                                ignore_margins, margins))

    def workspace_extremes(self) -> List[_w.CornerExtreme]:
        """The four corners of the joint-limit box (the paper's A-D)."""
        return self._run(ops.workspace_extremes())

    def inscribed_rectangle(self, cell_mm: float = 0.0, *,
                            margins: Optional[Margins] = None
                            ) -> _w.GetInscribedRectangleResponse:
        """The largest axis-aligned rectangle inside the workspace
        (`rectangle`, mm) and its `area_mm2`; cell_mm: the search's raster
        cell (0: 0.5 mm)."""
        return self._run(ops.inscribed_rectangle(cell_mm, margins))

    def sample_workspace_grid(self, region: Tuple[float, float, float, float],
                              cell_mm: float, *,
                              margins: Optional[Margins] = None
                              ) -> WorkspaceGrid:
        """Cells of cell_mm over region (x_min_mm, y_min_mm, x_max_mm,
        y_max_mm) with reachability, failure, condition number and
        singularity distances: a WorkspaceGrid of numpy arrays (rows,
        columns)."""
        return self._run(ops.sample_workspace_grid(region, cell_mm, margins))

    def check_segment(self, start: Point, end: Point, *,
                      margins: Optional[Margins] = None) -> _w.PathCheckResult:
        """Certified check that the segment start -> end ((x_mm, y_mm))
        stays inside the workspace."""
        return self._run(ops.check_segment(start, end, margins))

    def check_arc(self, center: Point, radius_mm: float,
                  start_angle_rad: float = 0.0, sweep_rad: float = 2 * math.pi,
                  *, margins: Optional[Margins] = None) -> _w.PathCheckResult:
        """Certified check that the arc about center (mm) of radius_mm from
        start_angle_rad by sweep_rad (signed, counter-clockwise positive)
        stays inside."""
        return self._run(ops.check_arc(center, radius_mm, start_angle_rad,
                                       sweep_rad, margins))


def connect(target: Optional[str] = None, timeout: float = 10.0, *,
            token: Optional[str] = None, tls: Optional[bool] = None,
            tls_ca: Optional[str] = None, tls_cert: Optional[str] = None,
            tls_key: Optional[str] = None,
            tls_server_name: Optional[str] = None) -> Robot:
    """Opens a channel to d2deltad at `target` (host:port; None: the
    D2DELTA_TARGET environment variable, else 127.0.0.1:50051, as d2ctl).
    timeout: the per-call timeout of unary calls, s.

    token: sent as "authorization: Bearer TOKEN" with every call.
    tls: TLS with the system's roots; tls_ca: a CA bundle (PEM file) for
    the server's certificate instead; tls_cert/tls_key: the client's
    certificate and key (mutual TLS); tls_server_name: the name to check in
    the server's certificate. Unset ones come from D2DELTA_TOKEN,
    D2DELTA_TLS_CA, D2DELTA_TLS_CERT, D2DELTA_TLS_KEY,
    D2DELTA_TLS_SERVER_NAME (docs/security.md)."""
    channel, closable = make_channel(target, token, tls, tls_ca,
                                     tls_cert, tls_key, tls_server_name)
    return Robot(channel, timeout, closable)
