"""Streams have no total timeout unless asked; unary calls keep the
per-call timeout. Counted, not timed: a state stream at 10 ms needs at
least 1.49 s to deliver 150 messages (the server paces it), three times a
per-call timeout of 0.5 s."""

import pytest

import d2delta


def test_a_stream_outlives_the_per_call_timeout(server):
    with d2delta.connect(server.target, timeout=0.5) as robot:
        count = 0
        for _ in robot.watch(0.01):
            count += 1
            if count == 150:
                break
        assert count == 150
        answers = list(robot.stream_ik(([10.0], [-150.0])
                                       for _ in range(20)))
        assert len(answers) == 20


def test_a_stream_ends_at_its_own_timeout_when_given(server):
    with d2delta.connect(server.target) as robot:
        count = 0
        with pytest.raises(d2delta.DeadlineError):
            for _ in robot.watch(0.01, timeout_s=0.3):
                count += 1
                assert count < 10000, "the stream did not end"
        assert count > 0


def test_a_unary_call_keeps_the_per_call_timeout(server):
    with d2delta.connect(server.target, timeout=0.5) as robot:
        with robot.lease("pytest-timeouts"):
            robot.enable()
            robot.move_line(0, -150)
            started = robot.move_line(0, -170, tool_speed_mm_per_s=5,
                                      wait=False)  # about 4 s
            # wait() has its own timeout; the motion outlasts this one.
            with pytest.raises(d2delta.DeadlineError):
                robot.wait(started.motion_id, timeout_s=0.2)
            robot.stop()
