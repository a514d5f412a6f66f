"""Motion calls of the asyncio client (mixed into d2delta.aio.Robot): the
calls of d2delta._motion, awaited; follow() and watch() are async
iterators. Requests come from d2delta._motion_ops, shared with the sync
client; docstrings from the sync client's methods (docs_from)."""

import os
from typing import (Any, AsyncIterator, Dict, Iterable, List, Optional,
                    Sequence, Tuple, Union)

from d2delta.v1 import motion_service_pb2 as _m

from .. import _motion_ops as ops
from .._lease_policy import OnLost
from .._motion import MotionMixin as SyncMotion
from .._motion_ops import Event
from .._ops import Point, Unary
from ._base import AsyncBase, docs_from
from ._lease import Lease


@docs_from(SyncMotion)
class MotionMixin(AsyncBase):
    def lease(self, holder: str, ttl_s: Optional[float] = None, *,
              on_lost: Optional[OnLost] = None) -> Lease:
        """The lease, acquired by `async with` (or `await .acquire()`);
        ttl_s: its time to live, s. on_lost(error) is called in the loop if
        it is lost; the next call that needs it raises LeaseLostError."""
        return Lease(self, holder, ttl_s, on_lost=on_lost)

    def take_over_lease(self, holder: str, ttl_s: Optional[float] = None, *,
                        on_lost: Optional[OnLost] = None) -> Lease:
        """As lease(), taking it from its holder (admin role)."""
        return Lease(self, holder, ttl_s, take_over=True, on_lost=on_lost)

    async def enable(self) -> _m.RobotState:
        return await self._run(ops.enable(self._lease_for_call()))

    async def disable(self) -> None:
        await self._run(ops.disable())

    async def reset_faults(self) -> _m.RobotState:
        return await self._run(ops.reset_faults(self._lease_for_call()))

    async def _move(self, kind: str, move: Any, preempt: bool, wait: bool,
                    limits: Dict[str, Any]) -> _m.MotionStatus:
        status = await self._run(ops.move(kind, self._lease_for_call(), move,
                                          preempt, limits))
        return await self.wait(status.motion_id) if wait else status

    async def move_joints(self, theta1_rad: Optional[float] = None,
                          theta4_rad: Optional[float] = None, *,
                          point: Optional[str] = None, preempt: bool = False,
                          wait: bool = True, **limits: Any
                          ) -> _m.MotionStatus:
        return await self._move(
            "joints", ops.joint_move(theta1_rad, theta4_rad, point), preempt,
            wait, limits)

    async def move_line(self, x_mm: Optional[float] = None,
                        y_mm: Optional[float] = None, *,
                        frame: Optional[str] = None,
                        point: Optional[str] = None,
                        events: Optional[Iterable[Event]] = None,
                        preempt: bool = False, wait: bool = True,
                        **limits: Any) -> _m.MotionStatus:
        move = ops.linear_move(x_mm, y_mm, frame, point)
        move.events.extend(ops.events(events))
        return await self._move("linear", move, preempt, wait, limits)

    async def move_arc(self, center: Point, sweep_rad: Optional[float] = None,
                       *, turns: Optional[float] = None,
                       radius_mm: Optional[float] = None,
                       start_angle_rad: Optional[float] = None,
                       frame: Optional[str] = None,
                       events: Optional[Iterable[Event]] = None,
                       preempt: bool = False, wait: bool = True,
                       **limits: Any) -> _m.MotionStatus:
        move = ops.arc_move(center, sweep_rad, turns, radius_mm,
                            start_angle_rad, frame)
        move.events.extend(ops.events(events))
        return await self._move("arc", move, preempt, wait, limits)

    async def move_circle(self, center: Point, radius_mm: float,
                          start_angle_rad: float = 0.0, turns: float = 1.0,
                          **kwargs: Any) -> _m.MotionStatus:
        return await self.move_arc(center, turns=turns, radius_mm=radius_mm,
                                   start_angle_rad=start_angle_rad, **kwargs)

    async def move_path(self, waypoints: Iterable[Point],
                        blend_mm: float = 0.0, *, frame: Optional[str] = None,
                        events: Optional[Iterable[Event]] = None,
                        preempt: bool = False, wait: bool = True,
                        **limits: Any) -> _m.MotionStatus:
        move = ops.path_move(waypoints, blend_mm, frame)
        move.events.extend(ops.events(events))
        return await self._move("path", move, preempt, wait, limits)

    async def plan(self, *,
                   joints: Union[None, str, Tuple[float, float]] = None,
                   line: Union[None, str, Point] = None,
                   arc: Optional[Dict[str, Any]] = None,
                   path: Optional[Sequence[Point]] = None,
                   blend_mm: float = 0.0, frame: Optional[str] = None,
                   start: Optional[Tuple[float, float]] = None,
                   sample_interval_s: float = 0.01,
                   **limits: float) -> _m.PlanMotionResponse:
        return await self._run(ops.plan(joints, line, arc, path, blend_mm,
                                        frame, start, sample_interval_s,
                                        limits))

    async def stop(self, category: int = 2) -> _m.StopResponse:
        return await self._run(ops.stop(category))

    async def wait(self, motion_id: int, timeout_s: Optional[float] = None,
                   check: bool = True) -> _m.MotionStatus:
        status = await self._run(
            Unary("motion", "WaitMotion", ops.wait_request(motion_id),
                  lambda r: r.motion),
            timeout=timeout_s if timeout_s is not None
            else ops.WAIT_FOREVER_S)
        return ops.checked(status, check)

    async def motion(self, motion_id: int) -> _m.MotionStatus:
        return await self._run(ops.motion(motion_id))

    async def state(self, frame: Optional[str] = None) -> _m.RobotState:
        return await self._run(ops.state(frame))

    async def cancel(self, motion_id: int, category: int = 2
                     ) -> _m.CancelMotionResponse:
        return await self._run(ops.cancel(motion_id, category))

    async def follow(self, motion_id: int, interval_s: float = 0.1, *,
                     timeout_s: Optional[float] = None
                     ) -> AsyncIterator[_m.MotionStatus]:
        async for message in self._stream(
                self._stubs.motion.WatchMotion,
                ops.follow_request(motion_id, interval_s), timeout_s):
            yield message.motion

    async def motions(self, page_size: int = 100
                      ) -> AsyncIterator[_m.MotionStatus]:
        token = ""
        while True:
            page = await self._run(ops.list_motions(page_size, token))
            for status in page.motions:
                yield status
            token = page.next_page_token
            if not token:
                return

    async def watch(self, interval_s: float = 0.01,
                    frame: Optional[str] = None, *,
                    timeout_s: Optional[float] = None
                    ) -> AsyncIterator[_m.RobotState]:
        async for message in self._stream(
                self._stubs.motion.StreamState,
                ops.watch_request(interval_s, frame), timeout_s):
            yield message.state

    async def record(self, motion_id: int) -> _m.GetExecutionRecordResponse:
        return await self._run(ops.record(motion_id))

    async def record_csv(self, motion_id: int,
                         path: Union[str, "os.PathLike[str]"]
                         ) -> List[Tuple[float, ...]]:
        # The file is written in the loop: a record is at most a few MB.
        return ops.write_record_csv(await self.record(motion_id), path)

    async def inject_fault(self, fault: str, clear: bool = False) -> None:
        await self._run(ops.inject_fault(fault, clear))

    async def delay_replies(self, method: str, delay_s: float,
                            count: int = 1) -> None:
        await self._run(ops.delay_replies(method, delay_s, count))
