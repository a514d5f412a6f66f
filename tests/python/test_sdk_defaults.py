"""One default per behaviour across d2ctl and the SDKs: the jog is
Cartesian by default (as `d2ctl jog`), and connect() takes its target from
D2DELTA_TARGET (else 127.0.0.1:50051), as d2ctl does."""

import pytest

import d2delta
import d2delta.aio


def test_the_default_jog_is_cartesian(robot):
    with robot.lease("pytest-default-jog"):
        robot.enable()
        robot.move_line(0, -150)
        with robot.jog(fractions=(0.5, 0.0)) as jog:
            # Counted state messages, not seconds: until it has moved.
            for n, s in enumerate(robot.watch(0.01)):
                assert n < 5000, "the jog never moved"
                if s.tool.x_mm > 2.0:
                    break
            jog.stop()
    # Cartesian: along +x at constant y (a joint jog of theta1 alone would
    # move the tool on an arc, y changing with x).
    assert jog.result is not None
    assert jog.result.final_tool.x_mm > 2.0
    assert jog.result.final_tool.y_mm == pytest.approx(-150, abs=0.2)


def test_connect_takes_the_target_from_the_environment(server, monkeypatch):
    monkeypatch.setenv("D2DELTA_TARGET", server.target)
    with d2delta.connect() as robot:
        assert robot.health() == "SERVING"
    monkeypatch.setenv("D2DELTA_TARGET", "127.0.0.1:1")  # nothing there
    with d2delta.connect(timeout=5) as robot:
        with pytest.raises(d2delta.ConnectionLostError):
            robot.info()
