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
        # The heartbeat's clock starts before the acquire is sent: the
        # server's count starts when it grants the lease, never earlier.
        asked_at = time.monotonic()
        self.info: _m.Lease
        self.info, self.previous_holder = robot._run(
            ops.acquire_lease(holder, ttl_s, take_over))
        self.lease_id: str = self.info.lease_id
        self.holder: str = self.info.holder
        #: The time to live the server granted, s.
        self.ttl_s: float = self.info.ttl.ToNanoseconds() * 1e-9
        self.lost: Optional[LeaseLostError] = None
        #: Renewals that failed and were tried again (a stalled machine, a
        #: restarting proxy, a passing server error).
        self.renewal_retries = 0
        self._on_lost = on_lost
        self._stop = threading.Event()
        # The renewal in flight, cancelled by release() so that it need not
        # wait for the renewal's deadline (up to the time to live).
        self._renewal_lock = threading.Lock()
        self._renewal: Any = None
        self._thread = threading.Thread(target=self._beat, args=(asked_at,),
                                        daemon=True)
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
        request = _m.RenewLeaseRequest(lease_id=self.lease_id)
        while not self._stop.wait(self.ttl_s / 3.0):
            sent = time.monotonic()
            while True:
                try:
                    self._renew(request, policy.renewal_timeout(
                        renewed_at, self.ttl_s, time.monotonic()))
                    renewed_at = sent
                    break
                except Exception as e:  # a closed channel raises ValueError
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

    def _renew(self, request: _m.RenewLeaseRequest, timeout_s: float) -> None:
        with self._renewal_lock:
            if self._stop.is_set():
                return
            self._renewal = self._robot._stubs.motion.RenewLease.future(
                request, timeout=timeout_s)
        try:
            self._renewal.result()
        finally:
            with self._renewal_lock:
                self._renewal = None

    def release(self) -> None:
        """Stops the heartbeat (cancelling a renewal in flight) and releases
        the lease (no error if it has lapsed already or the channel is
        closed)."""
        with self._renewal_lock:
            self._stop.set()
            if self._renewal is not None:
                self._renewal.cancel()
        if threading.current_thread() is not self._thread:  # not on_lost's
            self._thread.join()
        if self._robot._lease is self:
            self._robot._lease = None
        try:
            self._robot._stubs.motion.ReleaseLease(
                _m.ReleaseLeaseRequest(lease_id=self.lease_id), timeout=5)
        except grpc.RpcError:
            pass  # already lapsed or taken
        except ValueError:
            pass  # the channel is closed: the server lapses the lease

    def __enter__(self) -> "Lease":
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()
