"""Motion calls of the sync client (mixed into Robot).

    with robot.lease("my-script"):          # heartbeat runs in the background
        robot.enable()
        robot.move_line(20, -155)            # waits until the motion ends
        m = robot.move_circle((0, -155), radius_mm=20, start_angle_rad=0,
                              turns=2, tool_speed_mm_per_s=100)
        robot.record_csv(m.motion_id, "circle.csv")

Moves wait for their end by default (wait=False returns once started) and
raise MotionFailedError (with the final MotionStatus) when the motion does
not succeed, so a script stops at the first surprise. Requests are built
in _motion_ops.py (shared with d2delta.aio). Units: mm, rad, s; limits
(tool_speed_mm_per_s=..., ...) are MotionLimits fields.
"""

import os
from typing import (Any, Dict, Iterable, Iterator, List, Optional, Sequence,
                    Tuple, Union)

from d2delta.v1 import motion_service_pb2 as _m

from . import _motion_ops as ops
from ._base import SyncBase
from ._lease import Lease
from ._lease_policy import OnLost
from ._motion_ops import RECORD_CSV_COLUMNS, Event
from ._ops import Point, Unary

__all__ = ["Lease", "MotionMixin", "RECORD_CSV_COLUMNS"]


class MotionMixin(SyncBase):
    """Lease, power, moves, stop, wait, status streams and records."""

    # --- lease and power ---------------------------------------------------
    def lease(self, holder: str, ttl_s: Optional[float] = None, *,
              on_lost: Optional[OnLost] = None) -> Lease:
        """Acquires the lease (use as a context manager); ttl_s: its time to
        live, s (None: the server's, 0.5 s by default). on_lost(error) is
        called from the heartbeat thread if the lease is lost (lapsed or
        taken over); the next call that needs it raises that
        LeaseLostError."""
        return Lease(self, holder, ttl_s, on_lost=on_lost)

    def take_over_lease(self, holder: str, ttl_s: Optional[float] = None, *,
                        on_lost: Optional[OnLost] = None) -> Lease:
        """Takes the lease from its holder (admin role; audited): the old
        holder's motion stops and its next call raises LeaseLostError
        (LEASE_TAKEN). A Lease like lease()'s; previous_holder says from
        whom."""
        return Lease(self, holder, ttl_s, take_over=True, on_lost=on_lost)

    def enable(self) -> _m.RobotState:
        """Powers the drives (bumpless); returns the RobotState."""
        return self._run(ops.enable(self._lease_for_call()))

    def disable(self) -> None:
        """Category 1 stop (no lease needed)."""
        self._run(ops.disable())

    def reset_faults(self) -> _m.RobotState:
        """Clears a fault once its cause has gone (needs the lease)."""
        return self._run(ops.reset_faults(self._lease_for_call()))

    # --- moves ---------------------------------------------------------------
    def _move(self, kind: str, move: Any, preempt: bool, wait: bool,
              limits: Dict[str, Any]) -> _m.MotionStatus:
        status = self._run(ops.move(kind, self._lease_for_call(), move,
                                    preempt, limits))
        return self.wait(status.motion_id) if wait else status

    def move_joints(self, theta1_rad: Optional[float] = None,
                    theta4_rad: Optional[float] = None, *,
                    point: Optional[str] = None, preempt: bool = False,
                    wait: bool = True, **limits: Any) -> _m.MotionStatus:
        """Synchronised joint move to (theta1_rad, theta4_rad), rad, or to
        the taught point `point` (its joints)."""
        return self._move("joints", ops.joint_move(theta1_rad, theta4_rad,
                                                   point),
                          preempt, wait, limits)

    def move_line(self, x_mm: Optional[float] = None,
                  y_mm: Optional[float] = None, *, frame: Optional[str] = None,
                  point: Optional[str] = None,
                  events: Optional[Iterable[Event]] = None,
                  preempt: bool = False, wait: bool = True,
                  **limits: Any) -> _m.MotionStatus:
        """Straight line of the tool to the TCP target (x_mm, y_mm) in work
        frame `frame` (None: the robot frame), or to the taught point
        `point`. events: path-synchronised outputs [(output, value,
        arc_length_mm), ...]; the status's output_events say when each
        fired."""
        move = ops.linear_move(x_mm, y_mm, frame, point)
        move.events.extend(ops.events(events))
        return self._move("linear", move, preempt, wait, limits)

    def move_arc(self, center: Point, sweep_rad: Optional[float] = None, *,
                 turns: Optional[float] = None,
                 radius_mm: Optional[float] = None,
                 start_angle_rad: Optional[float] = None,
                 frame: Optional[str] = None,
                 events: Optional[Iterable[Event]] = None,
                 preempt: bool = False, wait: bool = True,
                 **limits: Any) -> _m.MotionStatus:
        """Arc of the TCP about `center` (x_mm, y_mm) from where it is, by
        sweep_rad (signed, counter-clockwise positive) or turns; with
        radius_mm and start_angle_rad, the arc as specified."""
        move = ops.arc_move(center, sweep_rad, turns, radius_mm,
                            start_angle_rad, frame)
        move.events.extend(ops.events(events))
        return self._move("arc", move, preempt, wait, limits)

    def move_circle(self, center: Point, radius_mm: float,
                    start_angle_rad: float = 0.0, turns: float = 1.0,
                    **kwargs: Any) -> _m.MotionStatus:
        """A circle as specified (centre mm, radius mm, start angle rad,
        turns); the TCP must be at its start point."""
        return self.move_arc(center, turns=turns, radius_mm=radius_mm,
                             start_angle_rad=start_angle_rad, **kwargs)

    def move_path(self, waypoints: Iterable[Point], blend_mm: float = 0.0, *,
                  frame: Optional[str] = None,
                  events: Optional[Iterable[Event]] = None,
                  preempt: bool = False, wait: bool = True,
                  **limits: Any) -> _m.MotionStatus:
        """Straight lines of the TCP through `waypoints` [(x_mm, y_mm), ...],
        inner corners rounded by blend_mm (0: sharp corners, where the
        motion stops). events: [(output, value, arc_length_mm or
        ("waypoint", i)), ...]."""
        move = ops.path_move(waypoints, blend_mm, frame)
        move.events.extend(ops.events(events))
        return self._move("path", move, preempt, wait, limits)

    def plan(self, *, joints: Union[None, str, Tuple[float, float]] = None,
             line: Union[None, str, Point] = None,
             arc: Optional[Dict[str, Any]] = None,
             path: Optional[Sequence[Point]] = None, blend_mm: float = 0.0,
             frame: Optional[str] = None,
             start: Optional[Tuple[float, float]] = None,
             sample_interval_s: float = 0.01,
             **limits: float) -> _m.PlanMotionResponse:
        """Dry run: one of joints=(theta1_rad, theta4_rad) or a taught
        point's name, line=(x_mm, y_mm) or a name, arc=dict(center=...,
        sweep_rad=... | turns=..., radius_mm=..., start_angle_rad=...),
        path=[(x_mm, y_mm), ...]; samples every sample_interval_s, s."""
        return self._run(ops.plan(joints, line, arc, path, blend_mm, frame,
                                  start, sample_interval_s, limits))

    # --- stop, wait, status --------------------------------------------------
    def stop(self, category: int = 2) -> _m.StopResponse:
        """Stops now: category 0 (power off), 1 (stop, then off), 2 (stop)."""
        return self._run(ops.stop(category))

    def wait(self, motion_id: int, timeout_s: Optional[float] = None,
             check: bool = True) -> _m.MotionStatus:
        """Waits until the motion ends (at most timeout_s, s; None: an
        hour) and returns its MotionStatus; raises MotionFailedError unless
        it succeeded (check=False returns the status whatever happened)."""
        status = self._run(Unary("motion", "WaitMotion",
                                 ops.wait_request(motion_id),
                                 lambda r: r.motion),
                           timeout=timeout_s if timeout_s is not None
                           else ops.WAIT_FOREVER_S)
        return ops.checked(status, check)

    def motion(self, motion_id: int) -> _m.MotionStatus:
        """The MotionStatus of a motion by id."""
        return self._run(ops.motion(motion_id))

    def state(self, frame: Optional[str] = None) -> _m.RobotState:
        """The RobotState now; its `tcp` in work frame `frame` (None: the
        robot frame)."""
        return self._run(ops.state(frame))

    def cancel(self, motion_id: int, category: int = 2
               ) -> _m.CancelMotionResponse:
        """Stops motion `motion_id` and no other, by stop category;
        `cancelled` is False when it had already ended."""
        return self._run(ops.cancel(motion_id, category))

    def follow(self, motion_id: int, interval_s: float = 0.1, *,
               timeout_s: Optional[float] = None) -> Iterator[_m.MotionStatus]:
        """Yields MotionStatus messages of one motion with its progress: at
        once, every interval_s (>= 0.01 s) and when an output event fires,
        the last one showing how it ended. No total timeout unless
        timeout_s."""
        for message in self._stream(self._stubs.motion.WatchMotion,
                                    ops.follow_request(motion_id, interval_s),
                                    timeout_s):
            yield message.motion

    def motions(self, page_size: int = 100) -> Iterator[_m.MotionStatus]:
        """Every motion the server remembers, newest first (page by page)."""
        token = ""
        while True:
            page = self._run(ops.list_motions(page_size, token))
            yield from page.motions
            token = page.next_page_token
            if not token:
                return

    def watch(self, interval_s: float = 0.01, frame: Optional[str] = None, *,
              timeout_s: Optional[float] = None) -> Iterator[_m.RobotState]:
        """Yields RobotState messages every interval_s (>= 0.001 s), `tcp`
        in work frame `frame`. No total timeout unless timeout_s."""
        for message in self._stream(self._stubs.motion.StreamState,
                                    ops.watch_request(interval_s, frame),
                                    timeout_s):
            yield message.state

    # --- records -------------------------------------------------------------
    def record(self, motion_id: int) -> _m.GetExecutionRecordResponse:
        """Planned vs measured samples of a recent motion (mm, rad, s)."""
        return self._run(ops.record(motion_id))

    def record_csv(self, motion_id: int, path: Union[str, "os.PathLike[str]"]
                   ) -> List[Tuple[float, ...]]:
        """Writes the record as CSV (RECORD_CSV_COLUMNS); returns the rows."""
        return ops.write_record_csv(self.record(motion_id), path)

    # --- debug ---------------------------------------------------------------
    def inject_fault(self, fault: str, clear: bool = False) -> None:
        """Simulated backend only: 'drive_theta1', 'drive_theta4',
        'encoder_dropout', 'comm_timeout', 'emergency_stop'."""
        self._run(ops.inject_fault(fault, clear))

    def delay_replies(self, method: str, delay_s: float, count: int = 1
                      ) -> None:
        """Test hook (admin): the next `count` answers of MotionService
        `method` ("MoveLinear", ...) are sent delay_s late, after the call
        took effect (docs/api.md "Retries")."""
        self._run(ops.delay_replies(method, delay_s, count))
