"""Motion through the Python client against a real d2deltad (simulated
robot, real-time loop). Truth: the circle's geometry, FK through the server's
kinematics, the documented status codes and outcomes."""

import csv
import math
import pathlib
import subprocess
import sys
import threading
import time

import grpc
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_lease_enable_line_and_circle_with_record(robot, tmp_path):
    import d2delta
    with robot.lease("pytest") as lease:
        assert robot.enable().controller_state == 2  # IDLE
        assert robot.move_line(20, -155).outcome == 3  # SUCCEEDED
        done = robot.move_circle((0, -155), radius_mm=20, start_angle_rad=0,
                                 turns=1, tool_speed_mm_per_s=100)
        rows = robot.record_csv(done.motion_id, tmp_path / "c.csv")
        assert lease.error is None
    with open(tmp_path / "c.csv") as f:
        reader = csv.reader(f)
        assert tuple(next(reader)) == d2delta.RECORD_CSV_COLUMNS
        assert sum(1 for _ in reader) == len(rows)
    ix = {c: i for i, c in enumerate(d2delta.RECORD_CSV_COLUMNS)}
    # One turn at 100 mm/s: about 1.26 s of 1 ms samples.
    assert len(rows) > 1200
    # The measured tool point stays on the circle (radial error) whatever
    # the machine's load: a loop cycle that runs late makes the simulated
    # drives lag along the path, not leave it. Tracking along the path is
    # within 0.2 mm (docs/motion.md), except in the 20 ms after a late loop
    # cycle (a sample gap over 1.5 ms): the drives run on in real time while
    # a loaded machine stalls the loop, and settle within a few servo time
    # constants (6 ms). Those get 2 mm. The deterministic form of this
    # bound, on a simulated clock, is in controller_test.
    last_late_s = -1.0
    strict = 0
    worst_radial_mm = 0.0
    for i, r in enumerate(rows):
        assert math.hypot(r[ix["planned_x_mm"]], r[ix["planned_y_mm"]] + 155) \
            == pytest.approx(20.0, abs=1e-9)
        t = r[ix["time_s"]]
        if i > 0 and t - rows[i - 1][ix["time_s"]] > 1.5e-3:
            last_late_s = t
        radial_mm = abs(math.hypot(r[ix["measured_x_mm"]],
                                   r[ix["measured_y_mm"]] + 155) - 20.0)
        worst_radial_mm = max(worst_radial_mm, radial_mm)
        error = math.hypot(r[ix["planned_x_mm"]] - r[ix["measured_x_mm"]],
                           r[ix["planned_y_mm"]] - r[ix["measured_y_mm"]])
        if t - last_late_s > 0.020:
            assert error < 0.2, (t, error)
            strict += 1
        else:
            assert error < 2.0, (t, error)
    assert worst_radial_mm < 0.2
    # Some of the motion must have run on time, or the along-path bound
    # was never checked.
    assert strict > 0.25 * len(rows)
    # Spot-check the commanded joints with the server's FK.
    for r in rows[::200]:
        pose = robot.fk(r[ix["commanded_theta1_rad"]],
                        r[ix["commanded_theta4_rad"]])
        assert pose.tool.x_mm == pytest.approx(r[ix["planned_x_mm"]], abs=1e-6)
        assert pose.tool.y_mm == pytest.approx(r[ix["planned_y_mm"]], abs=1e-6)


def test_moves_without_lease_fail_with_the_holder_named(server, robot):
    import d2delta
    with d2delta.connect(server.target) as other:
        with other.lease("cell-hmi"):
            with pytest.raises(d2delta.D2DeltaError) as e:
                robot.move_line(10, -150)
            assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION
            assert "cell-hmi" in e.value.message


def test_bad_input_names_the_field(robot):
    import d2delta
    with robot.lease("pytest"):
        robot.enable()
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.move_line(float("nan"), -150)
        assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
        assert e.value.field == "move.target.x_mm"
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.move_line(0, -260)
        assert e.value.code == grpc.StatusCode.OUT_OF_RANGE
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.move_line(10, -150, tool_speed_mm_per_s=1e9)
        assert e.value.code == grpc.StatusCode.OUT_OF_RANGE
        assert "tool_speed_mm_per_s" in e.value.message


def test_stop_from_another_client_without_lease(server, robot):
    import d2delta
    with robot.lease("pytest"):
        robot.enable()
        start = robot.move_line(-40, -150, wait=False, tool_speed_mm_per_s=20)
        time.sleep(0.3)
        with d2delta.connect(server.target) as observer:
            observer.stop()
        status = robot.wait(start.motion_id, check=False)
        assert status.outcome == 4  # STOPPED
        assert status.end_reason == "stop requested"


def test_watch_streams_state_to_observers(robot):
    states = []
    for s in robot.watch(interval_s=0.002):
        states.append(s)
        if len(states) == 50:
            break
    cycles = [s.cycle for s in states]
    assert cycles == sorted(cycles) and cycles[-1] > cycles[0]
    # 50 messages 2 ms apart: the loop ran about 100 cycles in between.
    assert 60 < cycles[-1] - cycles[0] < 400


def test_plan_is_a_dry_run(robot):
    plan = robot.plan(line=(10, -160), start=(0.0, 0.0), sample_interval_s=0.005)
    assert plan.duration.ToNanoseconds() > 0
    assert len(plan.samples) > 3
    assert plan.peak_tool_speed_mm_per_s > 0


def test_paper_circle_script_passes(server, tmp_path):
    out = subprocess.run(
        ["/usr/bin/python3", str(ROOT / "client/python/examples/paper_circle.py"),
         "--target", server.target, "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "PASS" in out.stdout
    assert (tmp_path / "paper_circle.csv").exists()
