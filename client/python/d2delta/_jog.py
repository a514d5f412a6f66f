"""Jogging and the speed override of the Python client (mixed into Robot).

    with robot.lease("hmi"):
        robot.enable()
        with robot.jog("cartesian", frame="tray") as jog:
            jog.set(0.5, 0.0)     # +x of the tray at half the jog speed
            time.sleep(1.0)
            jog.set(0.0, 0.0)     # brake (the stream stays open)
        print(jog.result.final_tool, jog.result.last_limit)
        robot.set_speed_override(25)   # programmed motions at 25 %

A jog moves the robot only while its stream is alive: the context manager
sends the current command every `period_s` (default 50 ms) from a thread,
so the server's deadman (200 ms by default) stops the robot if this process
stalls or dies. Leaving the block half-closes the stream; the server brakes
to rest and answers. Fractions are of the jog limits (default 10 % of the
motion limits), each in [-1, 1]: joint mode (theta1, theta4), Cartesian
mode (x, y) of the tool in the work frame `frame` (None: robot frame). The
jog stops at the edge of the workspace and the singularity margins; the
state feed names the edge (RobotState.jog_limit).
"""

import queue
import threading

import grpc

from d2delta.v1 import motion_service_pb2 as _m

# How long jog() waits for a refusal before it returns a running jog.
_START_CHECK_S = 0.1

_MODES = {"joint": _m.JOG_MODE_JOINT, "cartesian": _m.JOG_MODE_CARTESIAN}


class Jog:
    """A running jog (use as a context manager). `result` is the server's
    JogResponse once it has ended."""

    def __init__(self, robot, mode, frame, period_s, fractions):
        from ._client import D2DeltaError
        self._error_type = D2DeltaError
        if mode not in _MODES:
            raise ValueError(f"mode = {mode!r} must be one of {sorted(_MODES)}")
        self._period_s = period_s
        self._command = tuple(float(f) for f in fractions)
        self._lock = threading.Lock()
        self._closed = threading.Event()
        self._wake = queue.Queue()
        self.result = None
        first = _m.JogRequest(lease_id=robot._lease_id, mode=_MODES[mode],
                              frame=frame or "",
                              axis1_fraction=self._command[0],
                              axis2_fraction=self._command[1])
        self._future = robot._motion.Jog.future(self._requests(first))
        # A refused jog (lease, state) answers at once: raise it here.
        try:
            self._future.result(timeout=_START_CHECK_S)
        except grpc.FutureTimeoutError:
            pass  # running
        except grpc.RpcError as error:
            self._closed.set()
            raise D2DeltaError.from_rpc_error(error) from None

    def _requests(self, first):
        yield first
        while True:
            try:  # a new command at once, else a keep-alive every period
                self._wake.get(timeout=self._period_s)
            except queue.Empty:
                pass
            if self._closed.is_set():
                return  # half-close: the server brakes to rest and answers
            with self._lock:
                a, b = self._command
            yield _m.JogRequest(axis1_fraction=a, axis2_fraction=b)

    def set(self, axis1_fraction, axis2_fraction):
        """The wanted velocity of both axes, fractions of the jog limit."""
        with self._lock:
            self._command = (float(axis1_fraction), float(axis2_fraction))
        self._wake.put(None)

    def stop(self):
        """Brakes to rest; the jog stays open."""
        self.set(0.0, 0.0)

    @property
    def running(self):
        return not self._future.done()

    def close(self, timeout_s=10.0):
        """Ends the jog (after braking to rest) and returns the JogResponse.
        Raises D2DeltaError if something else ended it (deadman, stop, lease
        lapse, fault: ABORTED) or it could not start."""
        self._closed.set()
        self._wake.put(None)
        try:
            self.result = self._future.result(timeout=timeout_s)
        except grpc.RpcError as error:
            raise self._error_type.from_rpc_error(error) from None
        return self.result

    def __enter__(self):
        return self

    def __exit__(self, exc_type, *exc):
        if exc_type is None:
            self.close()
        else:  # keep the original error; still end the jog
            try:
                self.close()
            except self._error_type:
                pass


class JogMixin:
    """Jog and override methods; expects self._call, self._motion,
    self._lease_id (inside robot.lease)."""

    def jog(self, mode="joint", frame=None, *, period_s=0.05,
            fractions=(0.0, 0.0)):
        """Starts a jog; see the module docstring. Raises D2DeltaError
        (FAILED_PRECONDITION, INVALID_ARGUMENT) if it cannot start."""
        return Jog(self, mode, frame, period_s, fractions)

    def set_speed_override(self, percent):
        """Speed override of programmed motions, 0-100 %; the running motion
        follows it smoothly. Needs the lease."""
        return self._call(
            self._motion.SetSpeedOverride,
            _m.SetSpeedOverrideRequest(lease_id=self._lease_id,
                                       speed_override_percent=percent)
        ).speed_override_percent
