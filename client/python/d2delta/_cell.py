"""Cell calls of the Python client (mixed into Robot): taught points, work
frames and the tool offset, kept by the server in its state directory.

    robot.set_tool_offset(0, -12)                 # TCP = point o + (0, -12) mm
    robot.set_frame("tray", 10, -160, math.pi / 2)
    robot.teach("home")                           # the current pose
    robot.teach("pick", tcp=(5, 2), frame="tray") # a TCP in the tray frame
    with robot.lease("me"):
        robot.enable()
        robot.move_line(point="pick")             # to the taught pose
        robot.move_line(15, 2, frame="tray")      # a TCP target in the tray
        robot.move_joints(point="home")
    print(robot.state(frame="tray").tcp)          # the TCP in the tray

Units: mm and rad. A work frame is a placement in the robot frame:
p_robot = (x_mm, y_mm) + R(rotation_rad) p_frame, the rotation
counter-clockwise from the robot's +x. The tool offset is the tool centre
point (TCP) relative to point o, in the robot frame (the platform only
translates). Cartesian targets (move_line, move_arc, move_path, teach with
tcp=) are TCP positions in the given frame (None: the robot frame).
A taught point is a pose: its joints are the truth; its `tool` is point o by
the forward kinematics when it was taught. Names: 1-63 characters of a-z,
0-9, '-' and '_', starting with a letter.

Replacing or deleting a work frame and changing the tool offset are refused
while a motion runs (FAILED_PRECONDITION).
"""

from d2delta.v1 import cell_service_pb2 as _c
from d2delta.v1 import cell_service_pb2_grpc as _cg


class CellMixin:
    """Expects self._call and self._cell."""

    # --- taught points ---------------------------------------------------
    def teach(self, name, *, joints=None, tcp=None, frame=None, replace=False):
        """Stores a pose under `name` and returns the TaughtPoint.

        Neither joints nor tcp: the robot's current measured pose.
        joints=(theta1_rad, theta4_rad): that pose.
        tcp=(x_mm, y_mm): the TCP there, in work frame `frame` (None: the
          robot frame), through the inverse kinematics in the configured
          modes with the current tool offset (OUT_OF_RANGE if unreachable).
        replace: overwrite a point of that name (else ALREADY_EXISTS).
        """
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
        return self._call(self._cell.CreateTaughtPoint, request).point

    def points(self):
        """Every TaughtPoint, by name."""
        return list(self._call(self._cell.ListTaughtPoints,
                               _c.ListTaughtPointsRequest()).points)

    def point(self, name):
        """The TaughtPoint `name` (NOT_FOUND naming the known ones)."""
        return self._call(self._cell.GetTaughtPoint,
                          _c.GetTaughtPointRequest(point_id=name)).point

    def rename_point(self, old, new):
        """Renames a taught point; returns it under its new name
        (ALREADY_EXISTS if `new` is taken)."""
        return self._call(self._cell.RenameTaughtPoint,
                          _c.RenameTaughtPointRequest(point_id=old,
                                                      new_point_id=new)).point

    def delete_point(self, name):
        self._call(self._cell.DeleteTaughtPoint,
                   _c.DeleteTaughtPointRequest(point_id=name))

    # --- work frames -----------------------------------------------------
    def set_frame(self, name, x_mm, y_mm, rotation_rad=0.0, *, replace=False):
        """Creates work frame `name` with its origin at (x_mm, y_mm) in the
        robot frame and its x axis turned rotation_rad counter-clockwise from
        the robot's +x; returns the WorkFrame. replace: overwrite one of that
        name (else ALREADY_EXISTS; refused while a motion runs)."""
        frame = _c.WorkFrame(frame_id=name, x_mm=x_mm, y_mm=y_mm,
                             rotation_rad=rotation_rad)
        return self._call(self._cell.CreateWorkFrame,
                          _c.CreateWorkFrameRequest(frame=frame,
                                                    replace=replace)).frame

    def frames(self):
        """Every WorkFrame, by name."""
        return list(self._call(self._cell.ListWorkFrames,
                               _c.ListWorkFramesRequest()).frames)

    def delete_frame(self, name):
        """Deletes a work frame (refused while a motion runs)."""
        self._call(self._cell.DeleteWorkFrame,
                   _c.DeleteWorkFrameRequest(frame_id=name))

    # --- tool offset -----------------------------------------------------
    def tool_offset(self):
        """The TCP relative to point o, robot frame: (x_mm, y_mm)."""
        t = self._call(self._cell.GetToolOffset,
                       _c.GetToolOffsetRequest()).tool_offset
        return t.x_mm, t.y_mm

    def set_tool_offset(self, x_mm, y_mm):
        """Sets the TCP relative to point o (robot frame, mm); returns it as
        (x_mm, y_mm). Refused while a motion runs (FAILED_PRECONDITION)."""
        request = _c.UpdateToolOffsetRequest(
            tool_offset=_c.ToolOffset(x_mm=x_mm, y_mm=y_mm))
        t = self._call(self._cell.UpdateToolOffset, request).tool_offset
        return t.x_mm, t.y_mm


def cell_stub(channel):
    return _cg.CellServiceStub(channel)

