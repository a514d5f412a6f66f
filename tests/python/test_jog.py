"""Jogging and the speed override, end to end: the Python package and d2ctl
against a real d2deltad (simulated robot, real-time loop). Truth: the jog
limits (10 % of the motion limits by default), the deadman's timeout, the
workspace (CheckReachability), the documented status codes."""

import math
import os
import shutil
import subprocess
import time

import grpc
import pytest

from conftest import BUILD, skip_or_fail

JOG_SPEED_MM_PER_S = 25.0  # 10 % of 250 mm/s
# The control period of the test server (motion.cycle_hz, default 1000). A
# jog advances its setpoint one period per loop cycle, so the commanded tool
# point (the FK of RobotState.commanded_joints) moves at exactly the jog
# speed per counted cycle, where the speed by the clock drops on a loaded
# machine whose loop misses cycles (once 15.5 mm/s in CI), and the measured
# tool lags the setpoint by the servo: the cycle figure is gated, the clock
# figure reported.
CYCLE_S = 1e-3


def d2ctl(server, *args, timeout=30):
    return subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                           server.target, *args],
                          capture_output=True, text=True, timeout=timeout)


def tool(robot):
    s = robot.state()
    return s.tool.x_mm, s.tool.y_mm


def tool_at(robot):
    """(x_mm, y_mm, t_s): the tool and the time the loop measured it
    (RobotState.time, the loop's clock): speeds from these do not depend on
    how long the state call took on a loaded machine."""
    s = robot.state()
    return s.tool.x_mm, s.tool.y_mm, s.time.ToNanoseconds() * 1e-9


def commanded_at(robot):
    """(x_mm, y_mm, t_s, cycle): the commanded tool point (FK of the
    commanded joints) and the loop's time and cycle of that setpoint."""
    s = robot.state()
    c = robot.fk(s.commanded_joints.theta1_rad, s.commanded_joints.theta4_rad)
    return (c.tool.x_mm, c.tool.y_mm, s.time.ToNanoseconds() * 1e-9,
            s.cycle)


def per_cycle_speed(a, b):
    """mm/s along x between two commanded_at samples, by counted cycles."""
    return (b[0] - a[0]) / ((b[3] - a[3]) * CYCLE_S)


def at_jog_speed(robot, wait=lambda: time.sleep(0.02), guard_s=10.0):
    """commanded_at once the setpoint moves along x at the jog speed per
    cycle (however many cycles the loop managed meanwhile); wait() runs
    between samples (a unary jog keeps feeding there). guard_s: a hang
    guard only."""
    end = time.monotonic() + guard_s
    a = commanded_at(robot)
    while True:
        wait()
        b = commanded_at(robot)
        if b[3] > a[3] and \
                per_cycle_speed(a, b) > (1 - 1e-4) * JOG_SPEED_MM_PER_S:
            return b
        assert time.monotonic() < end, "the jog did not get to its speed"
        a = b


def jog_speeds(a, b):
    """(per cycle, by the clock) in mm/s between two commanded_at samples
    along x: the first gated, the second reported."""
    return per_cycle_speed(a, b), (b[0] - a[0]) / (b[2] - a[2])


def wait_at_rest(robot, timeout_s=3.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        s = robot.state()
        if s.controller_state == 2 and s.active_jog_id == 0 and \
                math.hypot(s.tool_velocity.vx_mm_per_s,
                           s.tool_velocity.vy_mm_per_s) < 0.05:
            return s
        time.sleep(0.02)
    raise AssertionError("the robot did not come to rest")


def wait_still(robot, timeout_s=5.0):
    """Polls until the tool stays within 0.02 mm over 0.3 s (a jog that
    came to rest, whether or not its session is still open); returns
    (x_mm, y_mm)."""
    end = time.monotonic() + timeout_s
    xa, ya = tool(robot)
    while True:
        time.sleep(0.3)
        xb, yb = tool(robot)
        if abs(xb - xa) < 0.02 and abs(yb - ya) < 0.02:
            return xb, yb
        assert time.monotonic() < end, "the tool did not come to rest"
        xa, ya = xb, yb


@pytest.fixture
def enabled(robot):
    with robot.lease("pytest-jog") as lease:
        robot.enable()
        robot.move_line(0, -155)
        yield robot
        assert lease.error is None


def test_a_cartesian_jog_moves_at_the_jog_speed_while_fed(enabled):
    robot = enabled
    x0, y0 = tool(robot)
    with robot.jog("cartesian") as jog:
        jog.set(1.0, 0.0)
        a = at_jog_speed(robot)
        time.sleep(0.4)
        b = commanded_at(robot)
        yb = b[1]
        state = robot.state()
        assert state.active_jog_id != 0
        assert state.controller_state == 3  # MOVING
    result = jog.result
    assert result.end_reason == "client ended the jog"
    per_cycle, by_clock = jog_speeds(a, b)
    print(f"jog speed {per_cycle:.3f} mm/s per cycle, {by_clock:.3f} mm/s "
          "by the loop's clock")
    assert per_cycle == pytest.approx(JOG_SPEED_MM_PER_S, rel=1e-4)
    assert yb == pytest.approx(y0, abs=0.05)  # along x only
    s = wait_at_rest(robot)
    assert s.tool.x_mm > x0 + 10
    assert result.final_tool.x_mm == pytest.approx(s.tool.x_mm, abs=0.05)
    assert result.commands >= 10  # fed every 50 ms


def test_the_deadman_stops_a_jog_whose_client_goes_quiet(enabled, server,
                                                         record_property):
    from d2delta.v1 import motion_service_pb2 as m
    robot = enabled
    sent = []

    def requests():
        yield m.JogRequest(lease_id=robot._lease_id,
                           mode=m.JOG_MODE_JOINT, axis1_fraction=1.0)
        sent.append(time.monotonic())
        time.sleep(1.5)  # a stalled client: no message for 1.5 s

    start = time.monotonic()
    with pytest.raises(grpc.RpcError) as e:
        robot._motion.Jog(requests(), timeout=10)
    ended = time.monotonic()
    # The deadman ended it while the client was silent: had the client's
    # own end (after its 1.5 s) come first, the call would have succeeded
    # ("client ended the jog"). That it fires within a cycle of the 200 ms
    # is ControllerJogTest's, on a stepped clock; the wall-clock time the
    # call took here is reported.
    assert e.value.code() == grpc.StatusCode.ABORTED
    assert "deadman" in e.value.details()
    assert "200 ms" in e.value.details()
    record_property("deadman_call_s", ended - start)
    wait_at_rest(robot)


def test_a_jog_stops_at_the_workspace_edge_and_says_where(enabled):
    robot = enabled
    with robot.jog("cartesian") as jog:
        jog.set(0.0, -1.0)  # straight down, far past the workspace
        limit = ""
        end = time.monotonic() + 8
        while time.monotonic() < end and not limit:
            limit = robot.state().jog_limit
            time.sleep(0.05)
        assert limit, "the jog never reached an edge"
        time.sleep(0.3)
        held = robot.state()
    assert jog.result.limit_holds >= 1
    assert jog.result.last_limit == limit
    reach = robot.reach(held.tool.x_mm, held.tool.y_mm)
    assert reach.reachable, reach
    # Drive back up: allowed.
    with robot.jog("cartesian") as jog:
        jog.set(0.0, 1.0)
        time.sleep(0.5)
    assert jog.result.final_tool.y_mm > held.tool.y_mm + 5


def test_a_joint_jog_in_a_work_frame_is_refused_and_cartesian_axes_rotate(
        enabled):
    import d2delta
    robot = enabled
    with pytest.raises(d2delta.D2DeltaError) as e:
        with robot.jog("joint", frame="nowhere"):
            pass
    assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    robot.set_frame("quarter", 0, -155, math.pi / 2, replace=True)
    x0, y0 = tool(robot)
    with robot.jog("cartesian", frame="quarter") as jog:
        jog.set(1.0, 0.0)  # +x of the frame is +y of the robot
        time.sleep(0.4)
    s = wait_at_rest(robot)
    assert s.tool.y_mm > y0 + 5
    assert s.tool.x_mm == pytest.approx(x0, abs=0.05)


def test_jogging_needs_the_lease_and_an_enabled_robot(server, robot):
    import d2delta
    with pytest.raises(d2delta.D2DeltaError) as e:
        robot.jog("joint")
    assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION
    with robot.lease("pytest-jog"):
        robot.disable()
        end = time.monotonic() + 5  # a category 1 stop, then off
        while robot.state().controller_state != 1:  # DISABLED
            assert time.monotonic() < end, robot.state()
            time.sleep(0.02)
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.jog("joint")
        assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION
        assert "disabled" in e.value.message
        with pytest.raises(d2delta.D2DeltaError) as e:
            with robot.jog("cartesian", fractions=(2.0, 0.0)):
                pass
        assert e.value.field == "axis1_fraction"


def test_the_speed_override_slows_the_running_move_smoothly(enabled, server):
    import d2delta
    robot = enabled
    # 40 mm at 20 mm/s: 2 s, long enough that the override lands early in
    # it however slow the calls are on a loaded machine.
    planned = robot.plan(line=(-40, -155), tool_speed_mm_per_s=20)
    m = robot.move_line(-40, -155, wait=False, tool_speed_mm_per_s=20)
    time.sleep(0.2)
    assert robot.set_speed_override(50) == 50
    # The scale ramps to 50 % (in 0.2 s of the loop's time; on a loaded
    # machine a state call may come before that): it gets there, exactly,
    # while the motion still runs. How fast it ramps is the controller
    # test's (stepped clock).
    end = time.monotonic() + 1.0
    while True:
        s = robot.state()
        assert s.active_motion_id == m.motion_id
        assert s.speed_override_percent == 50
        if s.effective_speed_override_percent == pytest.approx(50, abs=1e-6):
            break
        assert time.monotonic() < end, s.effective_speed_override_percent
        time.sleep(0.02)
    xa, _, ta = tool_at(robot)
    time.sleep(0.2)
    xb, _, tb = tool_at(robot)
    # The speed at 50 % is 10 mm/s by the loop's clock; a loaded machine's
    # late cycles slow it further (the plan advances at most a few periods
    # per cycle), so the figure is reported, and what is gated is that the
    # override slowed the move: below 3/4 of the 20 mm/s asked for, and
    # still moving (once 8.95 mm/s in CI with the ASan build beside it).
    speed = abs(xb - xa) / (tb - ta)
    print(f"speed at 50 % override: {speed:.2f} mm/s (10 by the plan)")
    assert 0.0 < speed < 0.75 * 20
    done = robot.wait(m.motion_id)
    took = (done.end_time.ToNanoseconds() -
            done.start_time.ToNanoseconds()) * 1e-9
    # Half speed doubles the plan time left when the override came (about
    # 1.8 s of 2 s; the ramp to 50 % takes 0.2 s): some 1.6 s longer, and
    # still 0.6 s longer had the override call taken a second.
    assert took > planned.duration.ToNanoseconds() * 1e-9 + 0.6
    # Another client may lower it but not raise it while we hold the lease.
    with d2delta.connect(server.target) as other:
        assert other.set_speed_override(20) == 20
        with pytest.raises(d2delta.D2DeltaError) as e:
            other.set_speed_override(80)
        assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION
        assert "lowering it does not" in e.value.message
        with pytest.raises(d2delta.D2DeltaError) as e:
            other.set_speed_override(120)
        assert e.value.field == "speed_override_percent"
    assert robot.set_speed_override(100) == 100


def test_d2ctl_jog_for_a_time_and_override(server, robot):
    with robot.lease("pytest-jog"):  # d2ctl takes a lease of its own
        robot.enable()
        robot.move_line(0, -155)
    q0 = robot.state().measured_joints.theta1_rad
    out = d2ctl(server, "jog", "joint", "--axis1", "0.5", "--for", "0.5")
    assert out.returncode == 0, out.stderr
    assert "jog ended: client ended the jog" in out.stdout
    q1 = robot.state().measured_joints.theta1_rad
    # 0.5 x 0.4 rad/s for 0.5 s, less the ramps.
    assert q1 - q0 == pytest.approx(0.1, abs=0.03)
    out = d2ctl(server, "override", "30")
    assert out.returncode == 0, out.stderr
    assert "speed override: 30 %" in out.stdout
    assert robot.state().speed_override_percent == 30
    out = d2ctl(server, "watch", "--count", "1")
    assert out.returncode == 0, out.stderr
    assert "override=30%" in out.stdout
    out = d2ctl(server, "override", "100")
    assert out.returncode == 0, out.stderr
    out = d2ctl(server, "override", "130")
    assert out.returncode == 2


@pytest.fixture
def patient_server(tmp_path):
    """A server whose jog deadman waits 1 s (motion.jog.timeout; default
    200 ms): for the terminal test, whose jog commands come from d2ctl
    behind tmux and a shell, ordinary processes on a loaded machine. The
    deadman itself is test_the_deadman_stops_a_jog_whose_client_goes_quiet's
    (and ControllerJogTest's, on a stepped clock)."""
    from conftest import ServerProcess
    config = tmp_path / "jog.yaml"
    config.write_text("motion:\n  jog:\n    timeout: 1s\n")
    s = ServerProcess("--config", str(config))
    yield s
    if s.proc.poll() is None:
        s.stop()


def test_d2ctl_interactive_jog_through_a_terminal(patient_server, tmp_path):
    """The interactive jog driven through a pseudo-terminal (tmux): a held
    arrow key (auto-repeat) moves, releasing it stops, q quits."""
    import d2delta
    if shutil.which("tmux") is None:
        skip_or_fail("needs tmux (scripts/install-deps.sh installs it)")
    server = patient_server
    robot = d2delta.connect(server.target)
    with robot.lease("pytest-jog"):
        robot.enable()
        robot.move_line(0, -155)
    session = f"d2jog{os.getpid()}"
    log = tmp_path / "jog.out"
    cmd = (f"{BUILD / 'bin' / 'd2ctl'} --target {server.target} jog cartesian"
           f" --fraction 1 > {log} 2>&1; echo EXIT=$? >> {log}; sleep 30")
    env = {**os.environ, "TMUX": ""}
    subprocess.run(["tmux", "-L", session, "new-session", "-d", "-s", session,
                    "-x", "120", "-y", "20", cmd], check=True, env=env)

    def keys(*k):
        subprocess.run(["tmux", "-L", session, "send-keys", "-t", session,
                        *k], check=True, env=env)
    try:
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and "jogging" not in (
                log.read_text() if log.exists() else ""):
            time.sleep(0.05)
        assert "jogging" in log.read_text()
        x0, y0 = tool(robot)
        # Hold Right: a press, then auto-repeat every 30 ms for 1 s. How far
        # it gets depends on how quickly a loaded machine delivers the keys
        # (each is a tmux process); the jog speed itself is judged by
        # test_a_cartesian_jog_moves_at_the_jog_speed_while_fed.
        for _ in range(34):
            keys("Right")
            time.sleep(0.03)
        # Released: it stops (within the repeat window and the brake) and
        # stays, having moved right only.
        xb, yb = wait_still(robot)
        assert xb > x0 + 2, (x0, xb)  # about 25 mm/s for 1 s when idle
        assert yb == pytest.approx(y0, abs=0.05)
        keys("Up")
        time.sleep(0.1)
        keys("Space")  # stops at once
        _, ya = wait_still(robot)
        assert ya > y0
        keys("q")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and "EXIT=" not in log.read_text():
            time.sleep(0.05)
        out = log.read_text()
        assert "EXIT=0" in out, out
        assert "jog ended: client ended the jog" in out
    finally:
        subprocess.run(["tmux", "-L", session, "kill-server"], env=env)
        robot.close()


# --- unary jog sessions (StartJog, UpdateJog, EndJog) ------------------------

class UnaryJog:
    """A jog session driven by unary calls, as a browser would."""

    def __init__(self, robot, mode, frame="", fractions=(0.0, 0.0)):
        from d2delta.v1 import motion_service_pb2 as m
        self.m, self.robot = m, robot
        self.stub = robot._motion
        started = self.stub.StartJog(m.StartJogRequest(
            lease_id=robot._lease_id, mode=mode, frame=frame,
            axis1_fraction=fractions[0], axis2_fraction=fractions[1]),
            timeout=5)
        self.jog_id = started.jog_id
        self.deadman_s = started.deadman_timeout.ToNanoseconds() * 1e-9

    def update(self, a, b):
        return self.stub.UpdateJog(self.m.UpdateJogRequest(
            lease_id=self.robot._lease_id, jog_id=self.jog_id,
            axis1_fraction=a, axis2_fraction=b), timeout=5)

    def feed(self, a, b, seconds, period_s=0.05):
        end = time.monotonic() + seconds
        replies = []
        while time.monotonic() < end:
            replies.append(self.update(a, b))
            time.sleep(period_s)
        return replies

    def end(self):
        return self.stub.EndJog(self.m.EndJogRequest(
            lease_id=self.robot._lease_id, jog_id=self.jog_id), timeout=10)


def test_a_unary_jog_session_moves_at_the_jog_speed_while_fed(enabled):
    from d2delta.v1 import motion_service_pb2 as m
    robot = enabled
    x0, y0 = tool(robot)
    jog = UnaryJog(robot, m.JOG_MODE_CARTESIAN)
    assert jog.deadman_s == pytest.approx(0.2)
    first = jog.feed(1.0, 0.0, 0.05)
    a = at_jog_speed(robot,
                     wait=lambda: first.extend(jog.feed(1.0, 0.0, 0.05)))
    replies = jog.feed(1.0, 0.0, 0.4)
    b = commanded_at(robot)
    yb = b[1]
    assert robot.state().active_jog_id == jog.jog_id
    result = jog.end()
    assert result.end_reason == "client ended the jog"
    per_cycle, by_clock = jog_speeds(a, b)
    print(f"jog speed {per_cycle:.3f} mm/s per cycle, {by_clock:.3f} mm/s "
          "by the loop's clock")
    assert per_cycle == pytest.approx(JOG_SPEED_MM_PER_S, rel=1e-4)
    assert yb == pytest.approx(y0, abs=0.05)
    s = wait_at_rest(robot)
    assert s.tool.x_mm > x0 + 10
    assert result.final_tool.x_mm == pytest.approx(s.tool.x_mm, abs=0.05)
    # StartJog's command and every UpdateJog.
    assert result.commands == 1 + len(first) + len(replies)
    # Ended: a further update says how it ended; EndJog again answers the
    # same summary.
    with pytest.raises(grpc.RpcError) as e:
        jog.update(0.5, 0.0)
    assert e.value.code() == grpc.StatusCode.ABORTED
    assert jog.end().final_tool == result.final_tool


def test_the_deadman_stops_a_unary_session_whose_client_goes_quiet(enabled):
    import d2delta
    from d2delta.v1 import motion_service_pb2 as m
    robot = enabled
    jog = UnaryJog(robot, m.JOG_MODE_JOINT, fractions=(1.0, 0.0))
    time.sleep(0.6)  # no UpdateJog for three deadman timeouts
    with pytest.raises(grpc.RpcError) as e:
        jog.update(1.0, 0.0)
    err = d2delta.D2DeltaError.from_rpc_error(e.value)
    assert err.code == grpc.StatusCode.ABORTED
    assert err.reason is d2delta.ErrorReason.DEADMAN_TIMEOUT
    assert err.metadata["jog_id"] == str(jog.jog_id)
    assert err.metadata["limit"] == "200"
    wait_at_rest(robot)
    assert jog.end().end_reason.startswith("deadman")


def test_a_unary_session_holds_at_the_edge_and_checks_its_input(enabled):
    import d2delta
    from d2delta.v1 import motion_service_pb2 as m
    robot = enabled
    jog = UnaryJog(robot, m.JOG_MODE_CARTESIAN)
    limit = ""
    end = time.monotonic() + 8
    while time.monotonic() < end and not limit:
        answer = jog.update(0.0, -1.0)  # straight down, past the edge
        limit = answer.limit
        time.sleep(0.05)
    assert limit, "the jog never reached an edge"
    # While held it names the way out: up, away from the lower edge.
    assert answer.limit_inward.axis2 > 0, answer
    assert abs(math.hypot(answer.limit_inward.axis1,
                          answer.limit_inward.axis2) - 1) < 1e-6, answer
    # Bad commands are refused by field and leave the session running.
    for a, field in ((2.0, "axis1_fraction"), (math.nan, "axis1_fraction")):
        with pytest.raises(grpc.RpcError) as e:
            jog.update(a, 0.0)
        err = d2delta.D2DeltaError.from_rpc_error(e.value)
        assert err.code == grpc.StatusCode.INVALID_ARGUMENT
        assert err.field == field
    assert jog.update(0.0, 0.0).limit_holds >= 1
    # A move while it runs names the jog.
    with pytest.raises(d2delta.D2DeltaError) as e:
        robot.move_line(0, -150)
    assert e.value.reason is d2delta.ErrorReason.JOG_RUNNING
    assert e.value.metadata["jog_id"] == str(jog.jog_id)
    result = jog.end()
    assert result.limit_holds >= 1 and result.last_limit == limit
    assert result.last_limit_inward.axis2 > 0, result
    held = wait_at_rest(robot)
    assert robot.reach(held.tool.x_mm, held.tool.y_mm).reachable
    # Unknown sessions and other leases.
    with pytest.raises(grpc.RpcError) as e:
        robot._motion.UpdateJog(m.UpdateJogRequest(
            lease_id=robot._lease_id, jog_id=10**9), timeout=5)
    assert d2delta.D2DeltaError.from_rpc_error(e.value).reason is \
        d2delta.ErrorReason.UNKNOWN_ID
    with pytest.raises(grpc.RpcError) as e:
        robot._motion.EndJog(m.EndJogRequest(
            lease_id="forged", jog_id=jog.jog_id), timeout=5)
    assert e.value.code() == grpc.StatusCode.FAILED_PRECONDITION
