"""A lease whose heartbeat fails is reported, not kept silent: the next
call that uses it raises LeaseLostError naming why, and on_lost hears of it
once. Two ways to lose it, both driven from outside: an admin's take-over
(the renewal answers LEASE_TAKEN), and a server that stops answering for
longer than the lease's time to live (SIGSTOP of the server process: the
renewals time out; after SIGCONT the server has lapsed it too). No
wall-clock gates: each test waits for the counted event (the callback),
with a generous hang guard."""

import signal
import threading
import time

import pytest

from conftest import ServerProcess

import d2delta

HANG_GUARD_S = 60.0


class Lost:
    """on_lost callback: the errors it was given, and an event."""

    def __init__(self):
        self.errors = []
        self.event = threading.Event()

    def __call__(self, error):
        self.errors.append(error)
        self.event.set()


def test_a_take_over_is_raised_on_the_next_call_and_reported(server):
    lost = Lost()
    with d2delta.connect(server.target) as robot, \
            d2delta.connect(server.target) as admin:
        with robot.lease("pytest-victim", ttl_s=0.6, on_lost=lost) as lease:
            robot.enable()
            with admin.take_over_lease("pytest-admin") as taken:
                assert taken.previous_holder == "pytest-victim"
                assert lost.event.wait(HANG_GUARD_S), "on_lost never came"
                with pytest.raises(d2delta.LeaseLostError) as e:
                    robot.move_line(0, -150)
                err = e.value
                assert err.reason is d2delta.ErrorReason.LEASE_TAKEN
                assert err.metadata.get("holder") == "pytest-admin"
                assert lease.lost is err and lease.error is err
                assert lost.errors == [err]
                # Lowering the override needs no lease: still allowed.
                assert robot.set_speed_override(100) == 100
                assert isinstance(err, d2delta.D2DeltaError)


def test_a_stalled_server_lapses_the_lease_and_the_client_says_so():
    s = ServerProcess()
    lost = Lost()
    try:
        with d2delta.connect(s.target, timeout=30) as robot:
            with robot.lease("pytest-stalled", ttl_s=0.5, on_lost=lost) as lease:
                robot.enable()
                s.proc.send_signal(signal.SIGSTOP)
                try:
                    # The renewals time out until the time to live has
                    # passed; then the heartbeat gives up and says so.
                    assert lost.event.wait(HANG_GUARD_S), "on_lost never came"
                finally:
                    s.proc.send_signal(signal.SIGCONT)
                err = lost.errors[0]
                assert isinstance(err, d2delta.LeaseLostError)
                assert err.reason is d2delta.ErrorReason.LEASE_EXPIRED
                assert "ttl_s = 0.5 s" in err.message
                assert lease.lease_id in err.message
                with pytest.raises(d2delta.LeaseLostError) as e:
                    robot.enable()
                assert e.value is err
                # The server agrees: the lease is gone, a new one is free
                # (once its loop, resumed, has seen the lapse).
                deadline = time.monotonic() + HANG_GUARD_S
                while True:
                    try:
                        again = robot.lease("pytest-after-stall")
                        break
                    except d2delta.LeaseError as held:
                        assert held.reason is d2delta.ErrorReason.LEASE_HELD
                        assert time.monotonic() < deadline, "never lapsed"
                        time.sleep(0.05)
                with again:
                    robot.enable()
            assert len(lost.errors) == 1
    finally:
        s.stop()
