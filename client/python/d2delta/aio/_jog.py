"""Jogging and the speed override of the asyncio client:

    async with robot.jog() as jog:      # Cartesian, every 0.05 s, as sync
        jog.set(0.5, 0.0)
        await asyncio.sleep(1.0)
    print(jog.result.final_tool)

The jog's commands go out from the stream's request iterator, which sends
the current command every period_s (the server's deadman stops the robot
if the loop stalls). A coroutine that hangs while the loop runs on does not
stop it: the last command keeps being sent, as in the sync client, so use
`async with` or stop and close the jog in a try/finally. See d2delta._jog
for the meaning of the fractions."""

import asyncio
from typing import Any, AsyncIterator, Optional, Tuple

import grpc

from d2delta.v1 import motion_service_pb2 as _m

from .. import _motion_ops as ops
from .._errors import D2DeltaError
from .._jog import DEFAULT_JOG_MODE, DEFAULT_JOG_PERIOD_S, START_CHECK_S
from .._jog import JogMixin as SyncJog
from ._base import AsyncBase, docs_from


class Jog:
    """A jog session: `async with robot.jog(...) as jog`. `result` is the
    server's JogResponse once it has ended."""

    def __init__(self, robot: AsyncBase, mode: str, frame: Optional[str],
                 period_s: float, fractions: Tuple[float, float]) -> None:
        self._robot = robot
        self._mode, self._frame = mode, frame
        self._period_s = period_s
        self._command = (float(fractions[0]), float(fractions[1]))
        self._wake = asyncio.Event()
        self._closed = False
        self.result: Optional[_m.JogResponse] = None
        self._task: "Optional[asyncio.Future[Any]]" = None

    async def start(self) -> "Jog":
        """Opens the stream; raises D2DeltaError if the server refuses the
        jog at once (lease, state)."""
        first = ops.jog_first(self._robot._lease_for_call(), self._mode,
                              self._frame, self._command)
        call = self._robot._stubs.motion.Jog(self._requests(first))
        task: "asyncio.Future[Any]" = asyncio.ensure_future(call)
        self._task = task
        done, _ = await asyncio.wait({task}, timeout=START_CHECK_S)
        if done:
            self._closed = True
            await self._result()
        return self

    async def _requests(self, first: _m.JogRequest
                        ) -> AsyncIterator[_m.JogRequest]:
        yield first
        while True:
            try:  # a new command at once, else a keep-alive every period
                await asyncio.wait_for(self._wake.wait(), self._period_s)
            except asyncio.TimeoutError:
                pass
            self._wake.clear()
            if self._closed:
                return  # half-close: the server brakes to rest and answers
            yield ops.jog_command(self._command)

    async def _result(self) -> _m.JogResponse:
        assert self._task is not None
        try:
            result: _m.JogResponse = await self._task
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None
        self.result = result
        return result

    def set(self, axis1_fraction: float, axis2_fraction: float) -> None:
        """The wanted velocity of both axes, fractions of the jog limit."""
        self._command = (float(axis1_fraction), float(axis2_fraction))
        self._wake.set()

    def stop(self) -> None:
        """Brakes to rest; the jog stays open."""
        self.set(0.0, 0.0)

    @property
    def running(self) -> bool:
        return self._task is not None and not self._task.done()

    async def close(self) -> _m.JogResponse:
        """Ends the jog (after braking to rest); returns the JogResponse or
        raises D2DeltaError if something else ended it."""
        self._closed = True
        self._wake.set()
        return await self._result()

    async def __aenter__(self) -> "Jog":
        return await self.start()

    async def __aexit__(self, exc_type: object, *exc: object) -> None:
        if exc_type is None:
            await self.close()
        else:  # keep the original error; still end the jog
            try:
                await self.close()
            except D2DeltaError:
                pass


@docs_from(SyncJog)
class JogMixin(AsyncBase):
    def jog(self, mode: str = DEFAULT_JOG_MODE, frame: Optional[str] = None,
            *, period_s: float = DEFAULT_JOG_PERIOD_S,
            fractions: Tuple[float, float] = (0.0, 0.0)) -> Jog:
        """A jog, started by `async with` (or `await .start()`): mode
        "cartesian" (default, as d2ctl's) or "joint"."""
        return Jog(self, mode, frame, period_s, fractions)

    async def set_speed_override(self, percent: float) -> float:
        return await self._run(ops.set_speed_override(self._lease_id, percent))
