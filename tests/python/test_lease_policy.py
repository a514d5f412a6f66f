"""Which renewal failures end a lease's heartbeat (d2delta._lease_policy,
shared by the sync and the asyncio client): the lease's own reasons and
auth failures at once, every other failure only once the lease would have
lapsed; and the LeaseLostError that says why, with the renewal's error as
its cause. Truth: the real server's answer for a lease it no longer holds;
synthetic statuses for the failures a healthy server does not produce."""

import threading

import grpc
import pytest

import d2delta
from d2delta import _lease_policy as policy
from d2delta._rpc import error_details_pb2, status_pb2
from d2delta.v1 import motion_service_pb2 as m

HANG_GUARD_S = 60.0


def test_a_lease_the_server_forgot_is_lost_with_its_reason_and_cause(server):
    lost = []
    event = threading.Event()

    def on_lost(error):
        lost.append(error)
        event.set()
    with d2delta.connect(server.target) as robot:
        lease = robot.lease("pytest-forgotten", ttl_s=0.6, on_lost=on_lost)
        # Released behind the heartbeat's back: the renewal is answered
        # LEASE_REQUIRED.
        robot._stubs.motion.ReleaseLease(
            m.ReleaseLeaseRequest(lease_id=lease.lease_id), timeout=5)
        assert event.wait(HANG_GUARD_S), "on_lost never came"
        err = lost[0]
        assert isinstance(err, d2delta.LeaseLostError)
        assert err.reason is d2delta.ErrorReason.LEASE_REQUIRED
        assert isinstance(err.__cause__, d2delta.LeaseError)
        assert err.__cause__.reason is d2delta.ErrorReason.LEASE_REQUIRED
        assert err.metadata["lease_id"] == lease.lease_id
        with pytest.raises(d2delta.LeaseLostError):
            robot.enable()


class Status(grpc.RpcError):
    """A failed call as grpc raises it: a code and, optionally, the
    server's ErrorInfo reason."""

    def __init__(self, code, reason=""):
        self._code = code
        self._reason = reason

    def code(self):
        return self._code

    def details(self):
        return "synthetic"

    def trailing_metadata(self):
        if not self._reason:
            return ()
        status = status_pb2.Status(code=self._code.value[0])
        status.details.add().Pack(error_details_pb2.ErrorInfo(
            reason=self._reason, domain="d2delta"))
        return (("grpc-status-details-bin", status.SerializeToString()),)


RETRIED = [Status(grpc.StatusCode.DEADLINE_EXCEEDED),
           Status(grpc.StatusCode.UNAVAILABLE),
           Status(grpc.StatusCode.INTERNAL),
           Status(grpc.StatusCode.RESOURCE_EXHAUSTED, "TOO_MANY_STREAMS"),
           Status(grpc.StatusCode.UNKNOWN)]
FINAL = [Status(grpc.StatusCode.FAILED_PRECONDITION, "LEASE_EXPIRED"),
         Status(grpc.StatusCode.FAILED_PRECONDITION, "LEASE_TAKEN"),
         Status(grpc.StatusCode.NOT_FOUND, "UNKNOWN_ID"),
         Status(grpc.StatusCode.FAILED_PRECONDITION, "LEASE_REQUIRED"),
         Status(grpc.StatusCode.UNAUTHENTICATED),
         Status(grpc.StatusCode.PERMISSION_DENIED, "ROLE_INSUFFICIENT"),
         ValueError("Cannot invoke RPC on closed channel!")]


@pytest.mark.parametrize("error", RETRIED, ids=lambda e: e.code().name)
def test_passing_failures_are_retried_until_the_lease_would_lapse(error):
    assert not policy.gives_up(error, renewed_at=0.0, ttl_s=1.0, now=0.9)
    assert policy.gives_up(error, renewed_at=0.0, ttl_s=1.0, now=1.0)
    lapsed = policy.lost_error("id", "me", 1.0, error)
    assert lapsed.reason is d2delta.ErrorReason.LEASE_EXPIRED
    assert "lapsed" in lapsed.message
    assert isinstance(lapsed.__cause__, d2delta.D2DeltaError)
    assert lapsed.__cause__.code is error.code()


@pytest.mark.parametrize("error", FINAL, ids=repr)
def test_the_leases_own_reasons_and_auth_failures_end_it_at_once(error):
    assert policy.gives_up(error, renewed_at=0.0, ttl_s=1.0, now=0.0)
    lost = policy.lost_error("id", "me", 1.0, error)
    assert isinstance(lost, d2delta.LeaseLostError)
    if isinstance(error, Status) and error._reason:
        assert lost.reason.value == error._reason
