"""Requests and answers of CellService (taught points, work frames, the tool
offset), shared by d2delta.Robot and d2delta.aio.Robot (_ops.py). Units: mm,
rad. A work frame is a placement in the robot frame: p_robot = (x_mm, y_mm)
+ R(rotation_rad) p_frame, counter-clockwise from the robot's +x. The tool
offset is the TCP relative to point o, in the robot frame.
"""

from typing import List, Optional, Tuple

from d2delta.v1 import cell_service_pb2 as _c

from ._ops import Point, Unary, identity


def teach(name: str, joints: Optional[Tuple[float, float]],
          tcp: Optional[Point], frame: Optional[str], replace: bool
          ) -> Unary[_c.TaughtPoint]:
    if joints is not None and tcp is not None:
        raise TypeError("give joints or tcp, not both")
    if frame is not None and tcp is None:
        raise TypeError("frame applies to tcp= only")
    request = _c.CreateTaughtPointRequest(point_id=name, frame=frame or "",
                                          replace=replace)
    if joints is not None:
        request.joints.theta1_rad, request.joints.theta4_rad = joints
    elif tcp is not None:
        request.tcp.x_mm, request.tcp.y_mm = tcp
    return Unary("cell", "CreateTaughtPoint", request, lambda r: r.point)


def points() -> Unary[List[_c.TaughtPoint]]:
    return Unary("cell", "ListTaughtPoints", _c.ListTaughtPointsRequest(),
                 lambda r: list(r.points))


def point(name: str) -> Unary[_c.TaughtPoint]:
    return Unary("cell", "GetTaughtPoint",
                 _c.GetTaughtPointRequest(point_id=name), lambda r: r.point)


def rename_point(old: str, new: str) -> Unary[_c.TaughtPoint]:
    return Unary("cell", "RenameTaughtPoint", _c.RenameTaughtPointRequest(
        point_id=old, new_point_id=new), lambda r: r.point)


def delete_point(name: str) -> Unary[_c.DeleteTaughtPointResponse]:
    return Unary("cell", "DeleteTaughtPoint",
                 _c.DeleteTaughtPointRequest(point_id=name), identity)


def set_frame(name: str, x_mm: float, y_mm: float, rotation_rad: float,
              replace: bool) -> Unary[_c.WorkFrame]:
    frame = _c.WorkFrame(frame_id=name, x_mm=x_mm, y_mm=y_mm,
                         rotation_rad=rotation_rad)
    return Unary("cell", "CreateWorkFrame", _c.CreateWorkFrameRequest(
        frame=frame, replace=replace), lambda r: r.frame)


def frames() -> Unary[List[_c.WorkFrame]]:
    return Unary("cell", "ListWorkFrames", _c.ListWorkFramesRequest(),
                 lambda r: list(r.frames))


def delete_frame(name: str) -> Unary[_c.DeleteWorkFrameResponse]:
    return Unary("cell", "DeleteWorkFrame",
                 _c.DeleteWorkFrameRequest(frame_id=name), identity)


def _offset(r: _c.GetToolOffsetResponse) -> Tuple[float, float]:
    return r.tool_offset.x_mm, r.tool_offset.y_mm


def tool_offset() -> Unary[Tuple[float, float]]:
    return Unary("cell", "GetToolOffset", _c.GetToolOffsetRequest(), _offset)


def set_tool_offset(x_mm: float, y_mm: float
                    ) -> Unary[Tuple[float, float]]:
    return Unary("cell", "UpdateToolOffset", _c.UpdateToolOffsetRequest(
        tool_offset=_c.ToolOffset(x_mm=x_mm, y_mm=y_mm)), _offset)
