"""Cell calls of the sync client (mixed into Robot): taught points, work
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

Units, frames and names: _cell_ops.py. Replacing or deleting a work frame
and changing the tool offset are refused while a motion runs (StateError,
CHANGE_UNDER_MOTION).
"""

from typing import List, Optional, Tuple

from d2delta.v1 import cell_service_pb2 as _c

from . import _cell_ops as ops
from ._base import SyncBase
from ._ops import Point


class CellMixin(SyncBase):
    # --- taught points ---------------------------------------------------
    def teach(self, name: str, *, joints: Optional[Tuple[float, float]] = None,
              tcp: Optional[Point] = None, frame: Optional[str] = None,
              replace: bool = False) -> _c.TaughtPoint:
        """Stores a pose under `name`: the current one, joints=(theta1_rad,
        theta4_rad), or the TCP tcp=(x_mm, y_mm) in work frame `frame`
        (through the IK; OutOfRangeError if unreachable). replace:
        overwrite (else NameTakenError)."""
        return self._run(ops.teach(name, joints, tcp, frame, replace))

    def points(self) -> List[_c.TaughtPoint]:
        """Every TaughtPoint, by name."""
        return self._run(ops.points())

    def point(self, name: str) -> _c.TaughtPoint:
        """The TaughtPoint `name` (NotFoundError naming the known ones)."""
        return self._run(ops.point(name))

    def rename_point(self, old: str, new: str) -> _c.TaughtPoint:
        """Renames a taught point; returns it under its new name."""
        return self._run(ops.rename_point(old, new))

    def delete_point(self, name: str) -> None:
        self._run(ops.delete_point(name))

    # --- work frames -----------------------------------------------------
    def set_frame(self, name: str, x_mm: float, y_mm: float,
                  rotation_rad: float = 0.0, *, replace: bool = False
                  ) -> _c.WorkFrame:
        """Work frame `name`: origin (x_mm, y_mm) in the robot frame, x axis
        turned rotation_rad counter-clockwise from the robot's +x."""
        return self._run(ops.set_frame(name, x_mm, y_mm, rotation_rad,
                                       replace))

    def frames(self) -> List[_c.WorkFrame]:
        """Every WorkFrame, by name."""
        return self._run(ops.frames())

    def delete_frame(self, name: str) -> None:
        """Deletes a work frame (refused while a motion runs)."""
        self._run(ops.delete_frame(name))

    # --- tool offset -----------------------------------------------------
    def tool_offset(self) -> Tuple[float, float]:
        """The TCP relative to point o, robot frame: (x_mm, y_mm)."""
        return self._run(ops.tool_offset())

    def set_tool_offset(self, x_mm: float, y_mm: float) -> Tuple[float, float]:
        """Sets the TCP relative to point o (robot frame, mm); returns it."""
        return self._run(ops.set_tool_offset(x_mm, y_mm))
