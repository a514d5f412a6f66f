"""Requests and answers of RobotService, KinematicsService and
WorkspaceService, shared by d2delta.Robot and d2delta.aio.Robot (_ops.py).

Units: mm and rad. Batch calls take lists or numpy arrays and return numpy
arrays: float64 for coordinates and angles, int32 for statuses (the
d2delta.v1.PointStatus values: 1 OK, 2 NOT_FINITE, 3 UNREACHABLE, 4
JOINT_LIMIT, 5 ASSEMBLY_MODE).
"""

import math
from dataclasses import dataclass
from typing import Any, NamedTuple, Optional, Tuple

import numpy as np
import numpy.typing as npt

from d2delta.v1 import kinematics_service_pb2 as _k
from d2delta.v1 import robot_service_pb2 as _r
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2 as _w

from ._ops import Margins, Point, Unary, identity, margins, tool_point

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]


class IkBatch(NamedTuple):
    """Checked IK of many points: angles in rad (meaningful where the
    status is OK, JOINT_LIMIT or ASSEMBLY_MODE) and PointStatus values."""
    theta1_rad: FloatArray
    theta4_rad: FloatArray
    statuses: IntArray


class FkBatch(NamedTuple):
    """FK of many joint pairs: tool points in mm and PointStatus values."""
    x_mm: FloatArray
    y_mm: FloatArray
    statuses: IntArray


@dataclass(frozen=True)
class WorkspaceGrid:
    """SampleWorkspaceGrid as arrays of shape (rows, columns), row i at
    y_mm[i], column j at x_mm[j] (cell centres, mm). condition_number is
    NaN where no solution exists; failure holds ReachFailure values;
    type1_rad/type2_rad the singularity distances (rad). `response` is the
    whole SampleWorkspaceGridResponse."""
    x_mm: FloatArray
    y_mm: FloatArray
    reachable: npt.NDArray[np.bool_]
    failure: IntArray
    condition_number: FloatArray
    type1_rad: FloatArray
    type2_rad: FloatArray
    reachable_cells: int
    cell_mm: float
    response: _w.SampleWorkspaceGridResponse


def floats(values: npt.ArrayLike, name: str) -> FloatArray:
    """A flat float64 array from a list or array (ValueError naming `name`
    if it is not one-dimensional)."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional; its shape is "
                         f"{array.shape}")
    return array


def _f64(values: Any) -> FloatArray:
    return np.asarray(values, dtype=np.float64)


def _i32(values: Any) -> IntArray:
    return np.asarray(values, dtype=np.int32)


def joints(theta1_rad: float, theta4_rad: float) -> types.JointAngles:
    return types.JointAngles(theta1_rad=theta1_rad, theta4_rad=theta4_rad)


_ELBOWS = {None: types.ELBOW_MODE_UNSPECIFIED, "out": types.ELBOW_MODE_OUT,
           "in": types.ELBOW_MODE_IN}
_ASSEMBLY = {"down": types.ASSEMBLY_MODE_DOWN, "up": types.ASSEMBLY_MODE_UP}


def _choice(table: Any, value: Any, name: str) -> Any:
    if value not in table:
        raise ValueError(f"{name} = {value!r} must be one of "
                         f"{sorted(k for k in table if k is not None)}")
    return table[value]


# --- robot -------------------------------------------------------------------
def info() -> Unary[_r.GetRobotInfoResponse]:
    return Unary("robot", "GetRobotInfo", _r.GetRobotInfoRequest(), identity)


# --- kinematics --------------------------------------------------------------
def forward_kinematics(theta1_rad: float, theta4_rad: float,
                       assembly_mode: Optional[str]
                       ) -> Unary[_k.ForwardKinematicsResponse]:
    request = _k.ForwardKinematicsRequest(joints=joints(theta1_rad,
                                                        theta4_rad))
    if assembly_mode is not None:
        request.assembly_mode = _choice(_ASSEMBLY, assembly_mode,
                                        "assembly_mode")
    return Unary("kin", "ForwardKinematics", request, identity)


def ik(x_mm: float, y_mm: float, left: Optional[str], right: Optional[str]
       ) -> Unary[_k.IkSolution]:
    request = _k.InverseKinematicsRequest(
        tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm),
        working_mode=types.WorkingMode(left=_choice(_ELBOWS, left, "left"),
                                       right=_choice(_ELBOWS, right,
                                                     "right")))
    return Unary("kin", "InverseKinematics", request,
                 lambda r: r.solutions[0])


def ik_all(x_mm: float, y_mm: float) -> Unary[list]:  # type: ignore[type-arg]
    request = _k.InverseKinematicsRequest(
        tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm), all_solutions=True)
    return Unary("kin", "InverseKinematics", request,
                 lambda r: list(r.solutions))


def jacobian(theta1_rad: float, theta4_rad: float,
             margins_rad: Optional[Margins]
             ) -> Unary[_k.ComputeJacobianResponse]:
    return Unary("kin", "ComputeJacobian", _k.ComputeJacobianRequest(
        joints=joints(theta1_rad, theta4_rad), margins=margins(margins_rad)),
        identity)


def forward_motion(joint_motion: types.JointMotion) -> Unary[types.ToolMotion]:
    return Unary("kin", "ForwardMotion",
                 _k.ForwardMotionRequest(joint_motion=joint_motion),
                 lambda r: r.tool_motion)


def inverse_motion(tool_motion: types.ToolMotion) -> Unary[types.JointMotion]:
    return Unary("kin", "InverseMotion",
                 _k.InverseMotionRequest(tool_motion=tool_motion),
                 lambda r: r.joint_motion)


def batch_ik(x_mm: npt.ArrayLike, y_mm: npt.ArrayLike) -> Unary[IkBatch]:
    request = _k.BatchInverseKinematicsRequest(
        x_mm=floats(x_mm, "x_mm").tolist(), y_mm=floats(y_mm, "y_mm").tolist())
    return Unary("kin", "BatchInverseKinematics", request, ik_batch)


def batch_fk(theta1_rad: npt.ArrayLike, theta4_rad: npt.ArrayLike
             ) -> Unary[FkBatch]:
    request = _k.BatchForwardKinematicsRequest(
        theta1_rad=floats(theta1_rad, "theta1_rad").tolist(),
        theta4_rad=floats(theta4_rad, "theta4_rad").tolist())
    return Unary("kin", "BatchForwardKinematics", request,
                 lambda r: FkBatch(_f64(r.x_mm), _f64(r.y_mm),
                                   _i32(r.statuses)))


def stream_ik_request(x_mm: npt.ArrayLike, y_mm: npt.ArrayLike
                      ) -> _k.StreamInverseKinematicsRequest:
    return _k.StreamInverseKinematicsRequest(
        x_mm=floats(x_mm, "x_mm").tolist(), y_mm=floats(y_mm, "y_mm").tolist())


def ik_batch(r: Any) -> IkBatch:
    """An IkBatch of a Batch- or StreamInverseKinematicsResponse."""
    return IkBatch(_f64(r.theta1_rad), _f64(r.theta4_rad), _i32(r.statuses))


# --- workspace ---------------------------------------------------------------
def reach(x_mm: float, y_mm: float, margins_rad: Optional[Margins]
          ) -> Unary[_w.CheckReachabilityResponse]:
    return Unary("ws", "CheckReachability", _w.CheckReachabilityRequest(
        tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm),
        margins=margins(margins_rad)), identity)


def workspace_boundary(vertex_spacing_mm: float, ignore_margins: bool,
                       margins_rad: Optional[Margins]
                       ) -> Unary[_w.GetWorkspaceBoundaryResponse]:
    return Unary("ws", "GetWorkspaceBoundary", _w.GetWorkspaceBoundaryRequest(
        vertex_spacing_mm=vertex_spacing_mm, ignore_margins=ignore_margins,
        margins=margins(margins_rad)), identity)


def workspace_extremes() -> Unary[list]:  # type: ignore[type-arg]
    return Unary("ws", "GetWorkspaceExtremes",
                 _w.GetWorkspaceExtremesRequest(), lambda r: list(r.corners))


def inscribed_rectangle(cell_mm: float, margins_rad: Optional[Margins]
                        ) -> Unary[_w.GetInscribedRectangleResponse]:
    return Unary("ws", "GetInscribedRectangle",
                 _w.GetInscribedRectangleRequest(
                     cell_mm=cell_mm, margins=margins(margins_rad)), identity)


def sample_workspace_grid(region: Tuple[float, float, float, float],
                          cell_mm: float, margins_rad: Optional[Margins]
                          ) -> Unary[WorkspaceGrid]:
    x_min, y_min, x_max, y_max = region
    request = _w.SampleWorkspaceGridRequest(
        region=types.Rectangle(x_min_mm=x_min, y_min_mm=y_min,
                               x_max_mm=x_max, y_max_mm=y_max),
        cell_mm=cell_mm, margins=margins(margins_rad))
    return Unary("ws", "SampleWorkspaceGrid", request, _grid)


def _grid(r: _w.SampleWorkspaceGridResponse) -> WorkspaceGrid:
    shape = (r.rows, r.columns)
    cells = r.cells

    def column(get: Any, dtype: Any) -> Any:
        return np.fromiter((get(c) for c in cells), dtype=dtype,
                           count=len(cells)).reshape(shape)

    centres_x = column(lambda c: c.center.x_mm, np.float64)
    centres_y = column(lambda c: c.center.y_mm, np.float64)
    return WorkspaceGrid(
        x_mm=centres_x[0, :].copy() if r.rows else _f64([]),
        y_mm=centres_y[:, 0].copy() if r.columns else _f64([]),
        reachable=column(lambda c: c.reachable, np.bool_),
        failure=column(lambda c: c.failure, np.int32),
        condition_number=column(
            lambda c: c.condition_number if c.HasField("condition_number")
            else math.nan, np.float64),
        type1_rad=column(lambda c: c.type1_rad, np.float64),
        type2_rad=column(lambda c: c.type2_rad, np.float64),
        reachable_cells=r.reachable_cells, cell_mm=r.cell_mm, response=r)


def check_segment(start: Point, end: Point, margins_rad: Optional[Margins]
                  ) -> Unary[_w.PathCheckResult]:
    return Unary("ws", "CheckSegment", _w.CheckSegmentRequest(
        start=tool_point(start), end=tool_point(end),
        margins=margins(margins_rad)), lambda r: r.result)


def check_arc(center: Point, radius_mm: float, start_angle_rad: float,
              sweep_rad: float, margins_rad: Optional[Margins]
              ) -> Unary[_w.PathCheckResult]:
    return Unary("ws", "CheckArc", _w.CheckArcRequest(
        center=tool_point(center), radius_mm=radius_mm,
        start_angle_rad=start_angle_rad, sweep_rad=sweep_rad,
        margins=margins(margins_rad)), lambda r: r.result)
