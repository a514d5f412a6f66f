"""The motion lease of the asyncio client, kept alive by a heartbeat task
(d2delta._lease_policy says when it gives up)."""

import asyncio
import logging
from typing import TYPE_CHECKING, Any, Optional

import grpc

from d2delta.v1 import motion_service_pb2 as _m

from .. import _lease_policy as policy
from .. import _motion_ops as ops
from .._errors import LeaseLostError

if TYPE_CHECKING:
    from ._base import AsyncBase

_log = logging.getLogger("d2delta")


class Lease:
    """The motion lease (robot.lease()): `async with robot.lease("me") as
    lease:` acquires it and releases it at the end of the block (which stops
    a running motion); or `await lease.acquire()` / `await
    lease.release()`. The heartbeat task renews it every ttl/3; when it
    fails for good, `lost` holds the LeaseLostError, the next call that uses
    the lease raises it, and `on_lost(error)` is called (in the loop)."""

    def __init__(self, robot: "AsyncBase", holder: str,
                 ttl_s: Optional[float], take_over: bool = False,
                 on_lost: Optional[policy.OnLost] = None) -> None:
        self._robot = robot
        self._request = (holder, ttl_s, take_over)
        self._on_lost = on_lost
        self.info: Optional[_m.Lease] = None
        self.previous_holder = ""
        self.lease_id = ""
        self.holder = holder
        self.ttl_s = 0.0
        self.lost: Optional[LeaseLostError] = None
        self.renewal_retries = 0
        self._task: "Optional[asyncio.Task[None]]" = None

    async def acquire(self) -> "Lease":
        # The heartbeat's clock starts before the acquire is sent: the
        # server's count starts when it grants the lease, never earlier.
        asked_at = asyncio.get_running_loop().time()
        info, self.previous_holder = await self._robot._run(
            ops.acquire_lease(*self._request))
        self.info = info
        self.lease_id = info.lease_id
        self.holder = info.holder
        self.ttl_s = info.ttl.ToNanoseconds() * 1e-9
        self._task = asyncio.create_task(self._beat(asked_at))
        self._robot._lease = self
        return self

    def check(self) -> str:
        """The lease id, or the LeaseLostError if the heartbeat failed."""
        if self.lost is not None:
            raise self.lost
        return self.lease_id

    async def _beat(self, renewed_at: float) -> None:
        loop = asyncio.get_running_loop()
        renew: Any = self._robot._stubs.motion.RenewLease
        request = _m.RenewLeaseRequest(lease_id=self.lease_id)
        while True:
            await asyncio.sleep(self.ttl_s / 3.0)
            sent = loop.time()
            while True:
                try:
                    await renew(request, timeout=policy.renewal_timeout(
                        renewed_at, self.ttl_s, loop.time()))
                    renewed_at = sent
                    break
                except Exception as e:  # a closed channel: not RpcError
                    if policy.gives_up(e, renewed_at, self.ttl_s,
                                       loop.time()):
                        self.lost = policy.lost_error(
                            self.lease_id, self.holder, self.ttl_s, e)
                        policy.report(self._on_lost, self.lost)
                        return
                    self.renewal_retries += 1
                    await asyncio.sleep(policy.RETRY_PAUSE_S)
                sent = loop.time()

    async def release(self) -> None:
        """Stops the heartbeat and releases the lease (no error if it has
        lapsed already)."""
        task, self._task = self._task, None
        if task is not None and task is not asyncio.current_task():
            task.cancel()
            # Whatever ended the task (its cancel, a bug) must not keep the
            # lease from being released.
            await asyncio.wait([task])
            if not task.cancelled() and task.exception() is not None:
                _log.error("the heartbeat of lease %s failed",
                           self.lease_id, exc_info=task.exception())
        if self._robot._lease is self:
            self._robot._lease = None
        try:
            await self._robot._stubs.motion.ReleaseLease(
                _m.ReleaseLeaseRequest(lease_id=self.lease_id), timeout=5)
        except grpc.RpcError:
            pass  # already lapsed or taken
        except ValueError:
            pass  # the channel is closed: the server lapses the lease

    async def __aenter__(self) -> "Lease":
        return await self.acquire()

    async def __aexit__(self, *exc: object) -> None:
        await self.release()
