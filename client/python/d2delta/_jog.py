"""Jogging and the speed override of the sync client (mixed into Robot).

    with robot.lease("hmi"):
        robot.enable()
        with robot.jog(frame="tray") as jog:   # Cartesian, as d2ctl's
            jog.set(0.5, 0.0)     # +x of the tray at half the jog speed
            time.sleep(1.0)
            jog.set(0.0, 0.0)     # brake (the stream stays open)
        print(jog.result.final_tool, jog.result.last_limit)
        robot.set_speed_override(25)   # programmed motions at 25 %

A jog moves the robot only while its stream is alive: a keep-alive thread
resends the last command every `period_s` (default 0.05 s), so the server's
deadman (200 ms by default) stops the robot if this process dies or stalls
as a whole. It does not watch the thread that calls set(): the keep-alive
repeats the last command whether that thread is alive or not, so a main
thread that hangs (or forgets to stop) after jog.set(0.5, 0) keeps the robot
jogging until the edge of the workspace. Stop it yourself: use the context
manager, or call jog.set()/jog.stop() and close() in a try/finally. Leaving
the block half-closes the stream; the server brakes to rest and answers.

Fractions are of the jog limits (default 10 % of the motion limits), each
in [-1, 1]: joint mode (theta1, theta4), Cartesian mode (x, y) of the tool
in the work frame `frame` (None: robot frame). The jog stops at the edge of
the workspace and the singularity margins; the state feed names the edge
(RobotState.jog_limit).
"""

import queue
import threading
from typing import Any, Iterator, Optional, Tuple

import grpc

from d2delta.v1 import motion_service_pb2 as _m

from . import _motion_ops as ops
from ._base import SyncBase
from ._errors import D2DeltaError

# How long jog() waits for a refusal before it returns a running jog, s.
START_CHECK_S = 0.1
#: The defaults of jog(), as d2ctl's.
DEFAULT_JOG_MODE = "cartesian"
DEFAULT_JOG_PERIOD_S = 0.05


class Jog:
    """A running jog (use as a context manager). `result` is the server's
    JogResponse once it has ended."""

    def __init__(self, robot: SyncBase, mode: str, frame: Optional[str],
                 period_s: float, fractions: Tuple[float, float]) -> None:
        self._period_s = period_s
        self._command = (float(fractions[0]), float(fractions[1]))
        first = ops.jog_first(robot._lease_for_call(), mode, frame,
                              self._command)
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._wake: "queue.Queue[None]" = queue.Queue()
        self.result: Optional[_m.JogResponse] = None
        self._future: Any = robot._stubs.motion.Jog.future(
            self._requests(first))
        # A refused jog (lease, state) answers at once: raise it here.
        try:
            self._future.result(timeout=START_CHECK_S)
        except grpc.FutureTimeoutError:
            pass  # running
        except grpc.RpcError as error:
            self._closed.set()
            raise D2DeltaError.from_rpc_error(error) from None

    def _requests(self, first: _m.JogRequest) -> Iterator[_m.JogRequest]:
        yield first
        while True:
            try:  # a new command at once, else a keep-alive every period
                self._wake.get(timeout=self._period_s)
            except queue.Empty:
                pass
            if self._closed.is_set():
                return  # half-close: the server brakes to rest and answers
            with self._lock:
                command = self._command
            yield ops.jog_command(command)

    def set(self, axis1_fraction: float, axis2_fraction: float) -> None:
        """The wanted velocity of both axes, fractions of the jog limit."""
        with self._lock:
            self._command = (float(axis1_fraction), float(axis2_fraction))
        self._wake.put(None)

    def stop(self) -> None:
        """Brakes to rest; the jog stays open."""
        self.set(0.0, 0.0)

    @property
    def running(self) -> bool:
        return not self._future.done()

    def close(self, timeout_s: float = 10.0) -> _m.JogResponse:
        """Ends the jog (after braking to rest) and returns the JogResponse.
        Raises D2DeltaError if something else ended it (deadman, stop, lease
        lapse, fault: ABORTED) or it could not start."""
        self._closed.set()
        self._wake.put(None)
        try:
            result: _m.JogResponse = self._future.result(timeout=timeout_s)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None
        self.result = result
        return result

    def __enter__(self) -> "Jog":
        return self

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            self.close()
        else:  # keep the original error; still end the jog
            try:
                self.close()
            except D2DeltaError:
                pass


class JogMixin(SyncBase):
    """Jog and override methods (inside robot.lease)."""

    def jog(self, mode: str = DEFAULT_JOG_MODE, frame: Optional[str] = None,
            *, period_s: float = DEFAULT_JOG_PERIOD_S,
            fractions: Tuple[float, float] = (0.0, 0.0)) -> Jog:
        """Starts a jog: mode "cartesian" (default, as d2ctl's) or "joint";
        commands resent every period_s, s. Raises D2DeltaError if it cannot
        start; see the module docstring."""
        return Jog(self, mode, frame, period_s, fractions)

    def set_speed_override(self, percent: float) -> float:
        """Speed override of programmed motions, 0-100 %; the running motion
        follows it smoothly. Raising it needs the lease."""
        return self._run(ops.set_speed_override(self._lease_id, percent))
