"""The lease heartbeat of both clients does not leave a lease or a channel
behind: an on_lost callback that raises is logged and release()/close()
still work; Robot.close() releases the lease it holds; a heartbeat whose
channel was closed under it reports the loss; release() cancels a renewal
in flight instead of waiting for its deadline. Truth: the real server (who
holds the lease), counted events with generous hang guards."""

import asyncio
import logging
import signal
import threading

import pytest

from conftest import ServerProcess

import d2delta
import d2delta.aio
from d2delta.v1 import motion_service_pb2 as m

HANG_GUARD_S = 60.0


class Lost:
    """on_lost callback: the errors it was given, and an event; raises
    `raises` after recording the error, if given."""

    def __init__(self, raises=None):
        self.errors = []
        self.event = threading.Event()
        self.raises = raises

    def __call__(self, error):
        self.errors.append(error)
        self.event.set()
        if self.raises is not None:
            raise self.raises


def forget_on_the_server(robot, lease):
    """Releases the lease behind the heartbeat's back: its next renewal is
    answered LEASE_REQUIRED."""
    robot._stubs.motion.ReleaseLease(
        m.ReleaseLeaseRequest(lease_id=lease.lease_id), timeout=5)


def callback_logged(caplog):
    return [r for r in caplog.records if r.name == "d2delta"
            and r.exc_info and isinstance(r.exc_info[1], RuntimeError)]


def test_a_raising_on_lost_is_logged_and_release_and_close_still_work(
        server, caplog):
    caplog.set_level(logging.ERROR, logger="d2delta")
    lost = Lost(raises=RuntimeError("the operator's handler broke"))
    robot = d2delta.connect(server.target)
    lease = robot.lease("pytest-raising-callback", ttl_s=0.6, on_lost=lost)
    forget_on_the_server(robot, lease)
    assert lost.event.wait(HANG_GUARD_S), "on_lost never came"
    lease._thread.join(HANG_GUARD_S)
    assert not lease._thread.is_alive()
    assert len(callback_logged(caplog)) == 1
    lease.release()
    assert robot._lease is None
    robot.close()
    with pytest.raises(ValueError):  # the channel is closed
        robot.info()


def test_aio_a_raising_on_lost_is_logged_and_release_and_close_still_work(
        server, caplog):
    caplog.set_level(logging.ERROR, logger="d2delta")
    lost = Lost(raises=RuntimeError("the operator's handler broke"))

    async def main():
        robot = d2delta.aio.connect(server.target)
        lease = await robot.lease("pytest-aio-raising-callback", ttl_s=0.6,
                                  on_lost=lost).acquire()
        await robot._stubs.motion.ReleaseLease(
            m.ReleaseLeaseRequest(lease_id=lease.lease_id), timeout=5)
        while not lost.event.is_set():
            await asyncio.sleep(0.01)
        await lease.release()  # not the callback's exception
        assert robot._lease is None
        await robot.close()
        with pytest.raises(Exception):  # the channel is closed
            await robot.info()
    asyncio.run(asyncio.wait_for(main(), HANG_GUARD_S))
    assert len(callback_logged(caplog)) == 1


def test_close_releases_the_lease_it_holds(server):
    lost = Lost()
    robot = d2delta.connect(server.target)
    # A long time to live: only a release frees it for the next client.
    lease = robot.lease("pytest-closed", ttl_s=30, on_lost=lost)
    robot.close()
    assert not lease._thread.is_alive()
    with d2delta.connect(server.target) as other:
        with other.lease("pytest-after-close"):
            pass
    assert lost.errors == []


def test_a_heartbeat_on_a_closed_channel_reports_the_loss():
    # Its own server: the lease, never released, stays held until it lapses.
    s = ServerProcess()
    lost = Lost()
    try:
        robot = d2delta.connect(s.target)
        lease = robot.lease("pytest-channel-closed", ttl_s=0.3, on_lost=lost)
        robot._closable.close()  # under the heartbeat, not by robot.close()
        assert lost.event.wait(HANG_GUARD_S), "on_lost never came"
        err = lost.errors[0]
        assert isinstance(err, d2delta.LeaseLostError)
        assert err.reason is d2delta.ErrorReason.LEASE_EXPIRED
        assert isinstance(err.__cause__, ValueError)
        assert lease.lost is err
        lease.release()  # tolerates the closed channel
        robot.close()
    finally:
        s.stop()


def test_release_cancels_a_renewal_in_flight():
    s = ServerProcess()
    try:
        robot = d2delta.connect(s.target, timeout=30)
        # ttl 30 s: a renewal sent to the stopped server waits up to ~20 s
        # for its deadline; release() must not.
        lease = robot.lease("pytest-release-in-flight", ttl_s=30)
        s.proc.send_signal(signal.SIGSTOP)
        try:
            waited = threading.Event()
            while lease._renewal is None:  # the first renewal, at ttl/3
                assert not waited.wait(0.05) and lease.lost is None
            released = threading.Thread(target=lease.release, daemon=True)
            released.start()
            # A hang guard (ReleaseLease itself has a 5 s deadline), far
            # shorter than what the renewal would have waited.
            released.join(10.0)
            assert not released.is_alive(), "release() waited for the renewal"
        finally:
            s.proc.send_signal(signal.SIGCONT)
        robot.close()
    finally:
        s.stop()
