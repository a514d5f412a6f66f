"""Motion through the Python client against a real d2deltad (simulated
robot, real-time loop). Truth: the circle's geometry, FK through the server's
kinematics, the documented status codes and outcomes."""

import csv
import math
import pathlib
import re
import subprocess
import sys
import time

import grpc
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_lease_enable_line_and_circle_with_record(robot, tmp_path,
                                                  record_property):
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
    # One turn at 100 mm/s: 1.26 s, and each cycle advances the plan by at
    # most five 1 ms periods (docs/motion.md), so at least 252 samples
    # whatever the machine's load; about 1260 on time.
    assert len(rows) > 1256 / 5
    # The measured tool point stays on the circle (radial error) whatever
    # the machine's load: a loop cycle that runs late makes the simulated
    # drives run on along the path, not leave it. Tracking along the path is
    # within 0.2 mm (docs/motion.md) on the cycles that ran on time; in the
    # 20 ms after a late cycle the drives run on at most 9.5 ms of travel
    # ahead (1 mm at 100 mm/s): 2 mm (d2delta.tracking). The deterministic
    # form of the 0.2 mm bound, on a stepped clock, is in controller_test.
    t = d2delta.tracking(robot.record(done.motion_id))
    assert t.samples == len(rows)
    worst_radial_mm = 0.0
    for r, error, on_time in zip(rows, t.errors_mm, t.on_time):
        assert math.hypot(r[ix["planned_x_mm"]], r[ix["planned_y_mm"]] + 155) \
            == pytest.approx(20.0, abs=1e-9)
        radial_mm = abs(math.hypot(r[ix["measured_x_mm"]],
                                   r[ix["measured_y_mm"]] + 155) - 20.0)
        worst_radial_mm = max(worst_radial_mm, radial_mm)
        assert error < (0.2 if on_time else 2.0), (r[ix["time_s"]], error)
    assert worst_radial_mm < 0.2
    # Some of the motion must have run on time, or the along-path bound
    # was never checked.
    assert t.on_time_samples > 0.25 * t.samples
    record_property("max_tracking_error_mm", t.max_error_mm)
    record_property("max_on_time_tracking_error_mm", t.max_on_time_error_mm)
    record_property("late_cycles", t.late_cycles)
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


def test_watch_streams_state_to_observers(robot, record_property):
    states = []
    for s in robot.watch(interval_s=0.002):
        states.append(s)
        if len(states) == 50:
            break
    cycles = [s.cycle for s in states]
    assert cycles == sorted(cycles) and cycles[-1] > cycles[0]
    # Never faster than asked: the server's ticker spaces the messages by
    # the interval on the steady clock, so 49 intervals span 98 ms of the
    # loop's clock (RobotState.time, taken by the loop), less the 1 ms a
    # snapshot may be old. Slower on a loaded machine: reported, not judged
    # (the client reads them through Python on a shared machine).
    span_s = (states[-1].time.ToNanoseconds() -
              states[0].time.ToNanoseconds()) * 1e-9
    assert span_s > 49 * 0.002 - 0.002, span_s
    record_property("mean_interval_cycles",
                    (cycles[-1] - cycles[0]) / (len(cycles) - 1))


def test_plan_is_a_dry_run(robot):
    plan = robot.plan(line=(10, -160), start=(0.0, 0.0), sample_interval_s=0.005)
    assert plan.duration.ToNanoseconds() > 0
    assert len(plan.samples) > 3
    assert plan.peak_tool_speed_mm_per_s > 0


def test_paper_circle_script_passes(server, tmp_path, record_property):
    # The interpreter running the tests: with the wheel installed in a venv
    # the example imports that package, else build/python.
    out = subprocess.run(
        [sys.executable, str(ROOT / "client/python/examples/paper_circle.py"),
         "--target", server.target, "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "PASS" in out.stdout
    assert (tmp_path / "paper_circle.csv").exists()
    # The figures it prints, reported (the raw maximum includes the samples
    # after late cycles, which the example does not judge by 0.2 mm).
    raw = re.search(r"max tracking error .* = (\S+) mm", out.stdout)
    on_time = re.search(r"on time: (\S+) mm", out.stdout)
    assert raw and on_time, out.stdout
    assert float(on_time.group(1)) <= 0.2
    record_property("max_tracking_error_mm", float(raw.group(1)))
    record_property("max_on_time_tracking_error_mm", float(on_time.group(1)))


class _TimedOut(grpc.RpcError, grpc.Call, grpc.Future):
    """A call that ended in DEADLINE_EXCEEDED, as the client sees one that
    took too long on a stalled machine (made up: a real call with a tiny
    deadline sometimes completes first)."""

    def code(self):
        return grpc.StatusCode.DEADLINE_EXCEEDED

    def details(self):
        return "injected by the test"

    def initial_metadata(self):
        return ()

    def trailing_metadata(self):
        return ()

    def is_active(self):
        return False

    def time_remaining(self):
        return None

    def cancel(self):
        return False

    def add_callback(self, callback):
        return False

    def cancelled(self):
        return False

    def running(self):
        return False

    def done(self):
        return True

    def result(self, timeout=None):
        raise self

    def exception(self, timeout=None):
        return self

    def traceback(self, timeout=None):
        return None

    def add_done_callback(self, fn):
        fn(self)


class _SlowRenewals(grpc.UnaryUnaryClientInterceptor):
    """The first `n` RenewLease calls time out (without reaching the
    server), the rest go through."""

    def __init__(self, n):
        self.left = n

    def intercept_unary_unary(self, continuation, details, request):
        if details.method.endswith("/RenewLease") and self.left > 0:
            self.left -= 1
            return _TimedOut()
        return continuation(details, request)


def _robot_with(server, interceptor):
    import d2delta
    channel = grpc.insecure_channel(server.target)
    return d2delta.Robot(grpc.intercept_channel(channel, interceptor), 10.0,
                         channel)


def test_the_lease_heartbeat_retries_a_slow_renewal(server, record_property):
    """A renewal that times out (here: the first three) is tried again
    within the lease's time to live instead of losing the lease (which
    would stop the robot). Truth: the server's lease holder, the client's
    retry count, no error."""
    slow = _SlowRenewals(3)
    with _robot_with(server, slow) as robot:
        with robot.lease("slow renewals", ttl_s=0.9) as lease:
            deadline = time.monotonic() + 10
            while slow.left > 0:
                assert time.monotonic() < deadline
                time.sleep(0.05)
            time.sleep(1.0)  # more than the ttl after the failures
            assert lease.error is None, lease.error
            assert lease.renewal_retries >= 3
            assert robot.state().lease_holder == "slow renewals"
        record_property("renewal_retries", lease.renewal_retries)


def test_the_lease_heartbeat_stops_at_once_when_the_lease_is_gone(server):
    """A renewal the server refuses (the lease was released behind the
    client's back) is not retried: the heartbeat ends with the error."""
    import d2delta
    from d2delta.v1 import motion_service_pb2 as mp
    with d2delta.connect(server.target) as robot:
        lease = robot.lease("released elsewhere", ttl_s=0.6)
        robot._motion.ReleaseLease(mp.ReleaseLeaseRequest(
            lease_id=lease.lease_id), timeout=5)
        deadline = time.monotonic() + 5
        while lease.error is None:
            assert time.monotonic() < deadline, "the heartbeat went on"
            time.sleep(0.02)
        assert isinstance(lease.error, d2delta.LeaseLostError)
        assert lease.error.code != grpc.StatusCode.DEADLINE_EXCEEDED
        assert lease.renewal_retries == 0
        lease.release()
