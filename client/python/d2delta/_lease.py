"""The motion lease of the sync client, kept alive by a heartbeat thread
(_lease_policy.py says when it gives up)."""

import threading
import time
from typing import TYPE_CHECKING, Any, Optional

import grpc

from d2delta.v1 import motion_service_pb2 as _m

from . import _lease_policy as policy
from . import _motion_ops as ops
from ._errors import LeaseLostError

if TYPE_CHECKING:
    from ._base import SyncBase


class Lease:
    """The motion lease (robot.lease()). A context manager: leaving the
    block releases it (which stops a running motion). The heartbeat renews
    it every ttl/3 from a thread; when it fails for good, `lost` holds the
    LeaseLostError, the next call that uses the lease raises it, and
    `on_lost(error)` is called from the heartbeat thread."""

    def __init__(self, robot: "SyncBase", holder: str, ttl_s: Optional[float],
                 take_over: bool = False,
                 on_lost: Optional[policy.OnLost] = None) -> None:
        self._robot = robot
        self.info: _m.Lease
        self.info, self.previous_holder = robot._run(
            ops.acquire_lease(holder, ttl_s, take_over))
        self.lease_id: str = self.info.lease_id
        self.holder: str = self.info.holder
        #: The time to live the server granted, s.
        self.ttl_s: float = self.info.ttl.ToNanoseconds() * 1e-9
        self.lost: Optional[LeaseLostError] = None
        #: Renewals that timed out or found the server unavailable and were
        #: tried again (a stalled machine, a restarting proxy).
        self.renewal_retries = 0
        self._on_lost = on_lost
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat,
                                        args=(time.monotonic(),), daemon=True)
        self._thread.start()
        robot._lease = self

    @property
    def error(self) -> Optional[LeaseLostError]:
        """The same as `lost` (the name of earlier releases)."""
        return self.lost

    def check(self) -> str:
        """The lease id, or the LeaseLostError if the heartbeat failed."""
        if self.lost is not None:
            raise self.lost
        return self.lease_id

    def _beat(self, renewed_at: float) -> None:
        renew: Any = self._robot._stubs.motion.RenewLease
        request = _m.RenewLeaseRequest(lease_id=self.lease_id)
        while not self._stop.wait(self.ttl_s / 3.0):
            sent = time.monotonic()
            while True:
                try:
                    renew(request, timeout=policy.renewal_timeout(
                        renewed_at, self.ttl_s, time.monotonic()))
                    renewed_at = sent
                    break
                except grpc.RpcError as e:
                    if self._stop.is_set():
                        return
                    if policy.gives_up(e, renewed_at, self.ttl_s,
                                       time.monotonic()):
                        self.lost = policy.lost_error(
                            self.lease_id, self.holder, self.ttl_s, e)
                        policy.report(self._on_lost, self.lost)
                        return
                    self.renewal_retries += 1
                    if self._stop.wait(policy.RETRY_PAUSE_S):
                        return
                sent = time.monotonic()

    def release(self) -> None:
        """Stops the heartbeat and releases the lease (no error if it has
        lapsed already)."""
        self._stop.set()
        self._thread.join()
        if self._robot._lease is self:
            self._robot._lease = None
        try:
            self._robot._stubs.motion.ReleaseLease(
                _m.ReleaseLeaseRequest(lease_id=self.lease_id), timeout=5)
        except grpc.RpcError:
            pass  # already lapsed or taken

    def __enter__(self) -> "Lease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
