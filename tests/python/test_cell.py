"""Taught points, work frames and the tool offset (CellService) through the
Python client and d2ctl, against a real d2deltad (simulated robot).

Truth: frame transforms worked by hand (p_robot = origin + R(rotation)
p_frame; TCP = o + tool offset), the server's own FK/IK (KinematicsService,
an independent path from the cell code), the values stored, and what a
restarted server loads from the same state directory."""

import json
import math
import re
import signal
import subprocess
import time

import grpc
import pytest

from conftest import BUILD, ServerProcess

# Tracking tolerance of the measured tool after a motion (docs/motion.md).
TRACK_MM = 0.2
IDLE, MOVING, STOPPING = 2, 3, 4


def to_robot(frame, p):
    """(origin x, origin y, rotation) applied to a point given in it."""
    ox, oy, r = frame
    c, s = math.cos(r), math.sin(r)
    return (ox + c * p[0] - s * p[1], oy + s * p[0] + c * p[1])


def from_robot(frame, p):
    ox, oy, r = frame
    c, s = math.cos(r), math.sin(r)
    dx, dy = p[0] - ox, p[1] - oy
    return (c * dx + s * dy, -s * dx + c * dy)


def measured_o(robot):
    """Point o of the measured joints, by the kinematics service."""
    q = robot.state().measured_joints
    tool = robot.fk(q.theta1_rad, q.theta4_rad).tool
    return tool.x_mm, tool.y_mm


def assert_near(actual, expected, tol):
    error = math.hypot(actual[0] - expected[0], actual[1] - expected[1])
    assert error < tol, (actual, expected, error)


def wait_not_moving(robot, timeout_s=5.0):
    end = time.monotonic() + timeout_s
    while robot.state().controller_state in (MOVING, STOPPING):
        assert time.monotonic() < end, "the robot did not come to rest"
        time.sleep(0.02)


def wait_moving(robot, timeout_s=2.0):
    end = time.monotonic() + timeout_s
    while robot.state().controller_state != MOVING:
        assert time.monotonic() < end, "the motion did not start"
        time.sleep(0.005)


@pytest.fixture
def cell(robot):
    """The module's server with no points, frames or tool offset, before
    and after the test."""
    def clear():
        wait_not_moving(robot)
        for p in robot.points():
            robot.delete_point(p.point_id)
        for f in robot.frames():
            robot.delete_frame(f.frame_id)
        robot.set_tool_offset(0.0, 0.0)
    clear()
    yield robot
    clear()


def numbers_after(prefix, text):
    """The two numbers of "PREFIX(a, b)" in `text`."""
    m = re.search(re.escape(prefix) + r"\(([-0-9.e]+), ([-0-9.e]+)\)", text)
    assert m, (prefix, text)
    return float(m.group(1)), float(m.group(2))


def d2ctl(server, *args, timeout=30):
    return subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                           server.target, *args],
                          capture_output=True, text=True, timeout=timeout)


def test_teach_the_current_pose_joints_and_manage_points(cell):
    robot = cell
    before = robot.state().measured_joints
    here = robot.teach("here")
    # The robot is at rest: the current pose is the measured joints.
    assert here.point_id == "here"
    assert here.joints.theta1_rad == pytest.approx(before.theta1_rad, abs=1e-4)
    assert here.joints.theta4_rad == pytest.approx(before.theta4_rad, abs=1e-4)
    fk = robot.fk(here.joints.theta1_rad, here.joints.theta4_rad).tool
    assert (here.tool.x_mm, here.tool.y_mm) == pytest.approx(
        (fk.x_mm, fk.y_mm), abs=1e-9)
    assert here.create_time.seconds > 1.6e9

    q = robot.ik(-20, -150)
    given = robot.teach("given", joints=(q.theta1_rad, q.theta4_rad))
    assert given.joints.theta1_rad == q.theta1_rad  # stored as given
    assert given.joints.theta4_rad == q.theta4_rad
    assert (given.tool.x_mm, given.tool.y_mm) == pytest.approx((-20, -150),
                                                               abs=1e-9)
    assert [p.point_id for p in robot.points()] == ["given", "here"]
    assert robot.point("given") == given

    renamed = robot.rename_point("given", "left-1")
    assert renamed.point_id == "left-1" and renamed.joints == given.joints
    assert [p.point_id for p in robot.points()] == ["here", "left-1"]
    robot.delete_point("here")
    import d2delta
    for call in (lambda: robot.point("here"), lambda: robot.point("given"),
                 lambda: robot.delete_point("here")):
        with pytest.raises(d2delta.D2DeltaError) as e:
            call()
        assert e.value.code == grpc.StatusCode.NOT_FOUND
        assert e.value.field == "point_id"
    # The message names the known points.
    assert "left-1" in e.value.message


def test_teach_a_tcp_in_a_rotated_frame_with_a_tool_offset(cell):
    robot = cell
    # Worked by hand: frame "jig" at (-30, -170), turned half a turn (its x
    # is the robot's -x, its y the robot's -y). TCP (-10, -12) in the jig
    # -> robot TCP (-30 + 10, -170 + 12) = (-20, -158); tool offset (-4, 6)
    # -> point o (-16, -164).
    jig = robot.set_frame("jig", -30, -170, math.pi)
    assert (jig.frame_id, jig.x_mm, jig.y_mm, jig.rotation_rad) == (
        "jig", -30, -170, math.pi)
    assert robot.set_tool_offset(-4, 6) == (-4, 6)
    assert robot.tool_offset() == (-4, 6)
    slot = robot.teach("slot", tcp=(-10, -12), frame="jig")
    q = robot.ik(-16, -164)
    assert slot.joints.theta1_rad == pytest.approx(q.theta1_rad, abs=1e-12)
    assert slot.joints.theta4_rad == pytest.approx(q.theta4_rad, abs=1e-12)
    assert (slot.tool.x_mm, slot.tool.y_mm) == pytest.approx((-16, -164),
                                                             abs=1e-9)

    # A general angle, through the formula: frame at (12, -150) turned
    # 0.3 rad; TCP (9, -7) in it.
    tilted = (12.0, -150.0, 0.3)
    robot.set_frame("tilted", *tilted)
    o = to_robot(tilted, (9, -7))
    o = (o[0] + 4, o[1] - 6)
    p = robot.teach("tilted-pick", tcp=(9, -7), frame="tilted")
    q = robot.ik(*o)
    assert p.joints.theta1_rad == pytest.approx(q.theta1_rad, abs=1e-12)
    assert p.joints.theta4_rad == pytest.approx(q.theta4_rad, abs=1e-12)
    # In the robot frame (no frame): TCP (x, y) -> o = (x + 4, y - 6).
    p = robot.teach("robot-frame", tcp=(0, -150))
    assert (p.tool.x_mm, p.tool.y_mm) == pytest.approx((4, -156), abs=1e-9)
    assert sorted(f.frame_id for f in robot.frames()) == ["jig", "tilted"]
    # The joints are the pose: a later tool offset does not change them,
    # but teaching the same TCP again then gives another pose (o = TCP).
    robot.set_tool_offset(0, 0)
    assert robot.point("slot") == slot
    again = robot.teach("slot", tcp=(-10, -12), frame="jig", replace=True)
    assert (again.tool.x_mm, again.tool.y_mm) == pytest.approx((-20, -158),
                                                               abs=1e-9)
    assert robot.point("slot") == again


def test_moves_to_taught_points_and_frame_targets_land_by_hand(cell):
    robot = cell
    # Frame "tray" at (0, -150) turned -90 degrees: its x is the robot's -y,
    # its y the robot's +x, so (a, b) in the tray is (b, -150 - a) in the
    # robot frame. Tool offset (0, -8): o = TCP - (0, -8) = TCP + (0, 8).
    tray = (0.0, -150.0, -math.pi / 2)
    robot.set_frame("tray", *tray)
    robot.set_tool_offset(0, -8)
    with robot.lease("pytest-cell"):
        robot.enable()
        home = robot.teach("home")
        # TCP (10, 12) in the tray -> robot TCP (12, -160) -> o (12, -152).
        pick = robot.teach("pick", tcp=(10, 12), frame="tray")
        assert (pick.tool.x_mm, pick.tool.y_mm) == pytest.approx((12, -152),
                                                                 abs=1e-9)
        assert robot.move_line(point="pick").outcome == 3  # SUCCEEDED
        assert_near(measured_o(robot), (12, -152), TRACK_MM)
        s = robot.state(frame="tray")
        assert s.tcp_frame == "tray"
        assert_near((s.tcp.x_mm, s.tcp.y_mm), (10, 12), TRACK_MM)
        s = robot.state()
        assert s.tcp_frame == ""
        assert_near((s.tcp.x_mm, s.tcp.y_mm), (12, -160), TRACK_MM)
        # tcp is `tool` plus the offset, in the same message.
        assert (s.tcp.x_mm, s.tcp.y_mm) == pytest.approx(
            (s.tool.x_mm, s.tool.y_mm - 8), abs=1e-9)

        # A TCP target in the tray: (-5, -20) -> robot TCP (-20, -145)
        # -> o (-20, -137).
        robot.move_line(-5, -20, frame="tray")
        assert_near(measured_o(robot), (-20, -137), TRACK_MM)
        # The state stream in the frame reports the TCP there too.
        for s in robot.watch(interval_s=0.005, frame="tray"):
            assert s.tcp_frame == "tray"
            assert_near((s.tcp.x_mm, s.tcp.y_mm), (-5, -20), TRACK_MM)
            break

        # A path in the tray, ending at (5, 0) -> robot TCP (0, -155) ->
        # o (0, -147).
        robot.move_path([(0, -10), (5, 0)], blend_mm=2, frame="tray")
        assert_near(measured_o(robot), (0, -147), TRACK_MM)

        # An arc in the tray: from (5, 0) about (5, 10), a quarter turn
        # counter-clockwise in the tray (a proper rotation keeps the
        # sense) ends at (5 + 10, 10) = (15, 10) -> robot TCP (10, -165)
        # -> o (10, -157).
        robot.move_arc((5, 10), math.pi / 2, frame="tray")
        assert_near(measured_o(robot), (10, -157), TRACK_MM)
        # A circle as specified in the tray: the TCP is at (15, 10), on the
        # circle about (5, 10) of radius 10 at 0 rad from the tray's x axis
        # (pi/2 less in the robot frame). It runs and comes back.
        robot.move_circle((5, 10), radius_mm=10, start_angle_rad=0,
                          turns=1, frame="tray", tool_speed_mm_per_s=100)
        assert_near(measured_o(robot), (10, -157), TRACK_MM)

        # Back to the taught pose by joints.
        robot.move_joints(point="home")
        q = robot.state().measured_joints
        assert q.theta1_rad == pytest.approx(home.joints.theta1_rad, abs=2e-3)
        assert q.theta4_rad == pytest.approx(home.joints.theta4_rad, abs=2e-3)
        assert_near(measured_o(robot), (home.tool.x_mm, home.tool.y_mm),
                    TRACK_MM)

        # Plans take the same targets without moving.
        plan = robot.plan(line="pick", sample_interval_s=0.01)
        end = plan.samples[-1].tool.position
        assert (end.x_mm, end.y_mm) == pytest.approx((12, -152), abs=1e-6)
        plan = robot.plan(line=(10, 12), frame="tray", sample_interval_s=0.01)
        end = plan.samples[-1].tool.position
        assert (end.x_mm, end.y_mm) == pytest.approx((12, -152), abs=1e-6)


def test_bad_references_names_and_changes_under_motion_are_refused(cell):
    import d2delta
    robot = cell

    def refused(call, code, field=None, text=None):
        with pytest.raises(d2delta.D2DeltaError) as e:
            call()
        assert e.value.code == code, e.value
        if field is not None:
            assert e.value.field == field, e.value
        if text is not None:
            assert text in e.value.message, e.value
        return e.value

    robot.set_frame("table", 0, -170)
    with robot.lease("pytest-cell"):
        robot.enable()
        home = robot.teach("home")
        # Unknown frames: NOT_FOUND naming the field and the known frames.
        e = refused(lambda: robot.move_line(0, -150, frame="nowhere"),
                    grpc.StatusCode.NOT_FOUND, "move.frame", '"nowhere"')
        assert "table" in e.message
        refused(lambda: robot.move_path([(0, 10)], frame="nowhere"),
                grpc.StatusCode.NOT_FOUND, "move.frame")
        refused(lambda: robot.move_arc((0, 10), 1.0, frame="nowhere"),
                grpc.StatusCode.NOT_FOUND, "move.frame")
        refused(lambda: robot.teach("p", tcp=(0, 10), frame="nowhere"),
                grpc.StatusCode.NOT_FOUND, "frame")
        refused(lambda: robot.state(frame="nowhere"),
                grpc.StatusCode.NOT_FOUND, "frame")
        # Unknown points, and a target and a point at once.
        refused(lambda: robot.move_line(point="nope"),
                grpc.StatusCode.NOT_FOUND, "move.taught_point", '"nope"')
        refused(lambda: robot.move_joints(point="nope"),
                grpc.StatusCode.NOT_FOUND, "move.taught_point")
        refused(lambda: robot.move_line(0, -150, point="home"),
                grpc.StatusCode.INVALID_ARGUMENT, "move.taught_point",
                "not both")
        refused(lambda: robot.move_joints(home.joints.theta1_rad,
                                          home.joints.theta4_rad,
                                          point="home"),
                grpc.StatusCode.INVALID_ARGUMENT, "move.taught_point",
                "not both")
        # The client refuses half a target before calling.
        with pytest.raises(TypeError):
            robot.move_line(1.0)
        with pytest.raises(TypeError):
            robot.teach("p", joints=(0, 0), tcp=(0, -150))

        # Names: taken, and outside the rule.
        refused(lambda: robot.teach("home"), grpc.StatusCode.ALREADY_EXISTS,
                text="replace")
        assert robot.teach("home", replace=True).point_id == "home"
        refused(lambda: robot.set_frame("table", 1, 2),
                grpc.StatusCode.ALREADY_EXISTS)
        assert robot.frames()[0].x_mm == 0  # unchanged
        robot.teach("other")
        # (ALREADY_EXISTS names the field in the message only.)
        e = refused(lambda: robot.rename_point("other", "home"),
                    grpc.StatusCode.ALREADY_EXISTS)
        assert e.message.startswith("new_point_id:")
        for bad in ("Home", "1st", "", "a b", "x" * 64):
            refused(lambda: robot.teach(bad), grpc.StatusCode.INVALID_ARGUMENT,
                    "point_id")
            refused(lambda: robot.set_frame(bad, 0, 0),
                    grpc.StatusCode.INVALID_ARGUMENT, "frame.frame_id")
        refused(lambda: robot.rename_point("other", "Other"),
                grpc.StatusCode.INVALID_ARGUMENT, "new_point_id")
        assert robot.teach("a" + "-_0" * 20 + "z").point_id.startswith("a-_0")
        # Bad values.
        refused(lambda: robot.set_tool_offset(float("nan"), 0),
                grpc.StatusCode.INVALID_ARGUMENT)
        refused(lambda: robot.set_tool_offset(800, 800),
                grpc.StatusCode.INVALID_ARGUMENT)
        refused(lambda: robot.set_frame("spin", 0, 0, 7.0),
                grpc.StatusCode.INVALID_ARGUMENT, "frame.rotation_rad")
        # An unreachable TCP: OUT_OF_RANGE, nothing stored.
        refused(lambda: robot.teach("far", tcp=(0, -1000)),
                grpc.StatusCode.OUT_OF_RANGE, text="tcp")
        refused(lambda: robot.point("far"), grpc.StatusCode.NOT_FOUND)
        assert robot.tool_offset() == (0, 0)

        # While a motion runs: no tool offset or frame changes.
        start = robot.move_line(25, -150, wait=False, tool_speed_mm_per_s=15)
        wait_moving(robot)
        refused(lambda: robot.set_tool_offset(1, 1),
                grpc.StatusCode.FAILED_PRECONDITION,
                text="while a motion runs")
        refused(lambda: robot.set_frame("table", 1, 1, replace=True),
                grpc.StatusCode.FAILED_PRECONDITION)
        refused(lambda: robot.delete_frame("table"),
                grpc.StatusCode.FAILED_PRECONDITION)
        robot.stop()
        assert robot.wait(start.motion_id, check=False).outcome == 4  # STOPPED
        wait_not_moving(robot)
        assert robot.set_tool_offset(1, 1) == (1, 1)
        assert robot.set_frame("table", 1, 1, replace=True).x_mm == 1


def test_points_frames_and_tool_survive_a_restart(tmp_path):
    import d2delta
    state_dir = tmp_path / "state"
    servers = []
    try:
        servers.append(ServerProcess(state_dir=state_dir))
        with d2delta.connect(servers[-1].target) as robot:
            robot.set_tool_offset(3.25, -7.5)
            robot.set_frame("fixture", 20.125, -140.5, 0.7)
            robot.set_frame("base", 0, 0)
            taught = [robot.teach("home"),
                      robot.teach("pick", tcp=(1.5, -3), frame="fixture"),
                      robot.teach("drop", joints=(-0.3, 0.25))]
        assert servers[-1].stop()[0] == 0
        assert (state_dir / "cell.json").exists()

        servers.append(ServerProcess(state_dir=state_dir))
        with d2delta.connect(servers[-1].target) as robot:
            assert robot.tool_offset() == (3.25, -7.5)
            frames = {f.frame_id: (f.x_mm, f.y_mm, f.rotation_rad)
                      for f in robot.frames()}
            assert frames == {"fixture": (20.125, -140.5, 0.7),
                              "base": (0, 0, 0)}
            # Exactly what was stored, creation times included.
            assert robot.points() == sorted(taught, key=lambda p: p.point_id)
            robot.rename_point("pick", "pick-a")
            robot.delete_point("drop")
            robot.delete_frame("base")
            robot.set_tool_offset(0, 1)
        # A change is on disk once the call returns: even a killed server
        # keeps it.
        servers[-1].stop(signal.SIGKILL)

        servers.append(ServerProcess(state_dir=state_dir))
        with d2delta.connect(servers[-1].target) as robot:
            assert [p.point_id for p in robot.points()] == ["home", "pick-a"]
            assert robot.point("pick-a").joints == taught[1].joints
            assert [f.frame_id for f in robot.frames()] == ["fixture"]
            assert robot.tool_offset() == (0, 1)
    finally:
        for s in servers:
            if s.proc.poll() is None:
                s.stop(signal.SIGKILL)


def test_d2ctl_cell_commands_and_moves(server, cell):
    robot = cell
    # Tool offset.
    out = d2ctl(server, "tool", "set", "0", "5")
    assert out.returncode == 0, out.stderr
    assert "(0.0000, 5.0000) mm" in out.stdout
    assert robot.tool_offset() == (0, 5)
    out = d2ctl(server, "tool", "show", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["tool_offset"] == {"x_mm": 0, "y_mm": 5}

    # Frames. "tray" at (-5, -150) turned 0.5 rad.
    tray = (-5.0, -150.0, 0.5)
    out = d2ctl(server, "frame", "set", "tray", "-5", "-150", "0.5")
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("tray")
    out = d2ctl(server, "frame", "set", "tray", "1", "1")
    assert out.returncode == 5 and "ALREADY_EXISTS" in out.stderr
    assert d2ctl(server, "frame", "set", "flat", "0", "-160").returncode == 0
    out = d2ctl(server, "frame", "set", "flat", "0", "-165",
                "--replace")
    assert out.returncode == 0, out.stderr
    out = d2ctl(server, "--json", "frame", "list")
    assert out.returncode == 0, out.stderr
    frames = {f["frame_id"]: f for f in json.loads(out.stdout)["frames"]}
    assert frames["tray"] == {"frame_id": "tray", "x_mm": -5, "y_mm": -150,
                              "rotation_rad": 0.5}
    assert frames["flat"]["y_mm"] == -165
    assert d2ctl(server, "frame", "delete", "flat").returncode == 0
    assert [f.frame_id for f in robot.frames()] == ["tray"]
    out = d2ctl(server, "frame", "delete", "flat")
    assert out.returncode == 5 and "NOT_FOUND" in out.stderr
    out = d2ctl(server, "frame", "list")
    assert out.returncode == 0 and out.stdout.startswith("tray"), out

    # Points: the current pose, joints, a TCP in the tray.
    before = robot.state().measured_joints
    out = d2ctl(server, "point", "save", "here")
    assert out.returncode == 0, out.stderr
    assert robot.point("here").joints.theta1_rad == pytest.approx(
        before.theta1_rad, abs=1e-4)
    out = d2ctl(server, "point", "save", "j", "--joints", "-0.3", "0.3")
    assert out.returncode == 0, out.stderr
    assert (robot.point("j").joints.theta1_rad,
            robot.point("j").joints.theta4_rad) == (-0.3, 0.3)
    out = d2ctl(server, "point", "save", "t", "--tcp", "4", "-6", "--frame",
                "tray")
    assert out.returncode == 0, out.stderr
    tcp = to_robot(tray, (4, -6))
    o = (tcp[0], tcp[1] - 5)
    q = robot.ik(*o)
    assert robot.point("t").joints.theta1_rad == pytest.approx(q.theta1_rad,
                                                               abs=1e-12)
    assert robot.point("t").joints.theta4_rad == pytest.approx(q.theta4_rad,
                                                               abs=1e-12)
    out = d2ctl(server, "point", "save", "t", "--joints", "-0.3", "0.3")
    assert out.returncode == 5 and "ALREADY_EXISTS" in out.stderr
    out = d2ctl(server, "point", "save", "Bad")
    assert out.returncode == 2 and "INVALID_ARGUMENT" in out.stderr
    out = d2ctl(server, "point", "save", "u", "--tcp", "0", "-150", "--frame",
                "nowhere")
    assert out.returncode == 5 and "NOT_FOUND" in out.stderr
    assert "nowhere" in out.stderr
    out = d2ctl(server, "point", "save", "u", "--joints", "0", "0", "--tcp",
                "0", "-150")
    assert out.returncode == 2  # a usage error
    out = d2ctl(server, "point", "save", "u", "--tcp", "0", "-1000")
    assert out.returncode == 3 and "OUT_OF_RANGE" in out.stderr

    out = d2ctl(server, "point", "list")
    assert out.returncode == 0, out.stderr
    assert [line.split()[0] for line in out.stdout.splitlines()] == [
        "here", "j", "t"]
    out = d2ctl(server, "point", "list", "--json")
    assert out.returncode == 0, out.stderr
    listed = json.loads(out.stdout)["points"]
    assert [p["point_id"] for p in listed] == ["here", "j", "t"]
    assert listed[1]["joints"] == {"theta1_rad": -0.3, "theta4_rad": 0.3}
    out = d2ctl(server, "point", "show", "t")
    assert out.returncode == 0, out.stderr
    shown = re.search(r"theta1 = ([-0-9.]+) rad, theta4 = ([-0-9.]+) rad",
                      out.stdout)
    assert shown, out.stdout
    assert float(shown.group(1)) == pytest.approx(q.theta1_rad, abs=1e-11)
    assert float(shown.group(2)) == pytest.approx(q.theta4_rad, abs=1e-11)
    assert_near(numbers_after("o = ", out.stdout), o, 1e-5)
    assert d2ctl(server, "point", "rename", "t", "t2").returncode == 0
    assert d2ctl(server, "point", "delete", "j").returncode == 0
    out = d2ctl(server, "point", "show", "j")
    assert out.returncode == 5 and "NOT_FOUND" in out.stderr
    assert [p.point_id for p in robot.points()] == ["here", "t2"]

    # Moves by name and in the tray (d2ctl takes the lease itself).
    assert d2ctl(server, "enable").returncode == 0
    out = d2ctl(server, "move", "line", "--point", "t2")
    assert out.returncode == 0, out.stdout + out.stderr
    assert_near(measured_o(robot), o, TRACK_MM)
    # TCP (-10, 4) in the tray.
    out = d2ctl(server, "move", "line", "-10", "4", "--frame", "tray")
    assert out.returncode == 0, out.stdout + out.stderr
    tcp = to_robot(tray, (-10, 4))
    assert_near(measured_o(robot), (tcp[0], tcp[1] - 5), TRACK_MM)
    out = d2ctl(server, "watch", "--frame", "tray", "--count", "1")
    assert out.returncode == 0, out.stderr
    assert_near(numbers_after("tcp=", out.stdout), (-10, 4), TRACK_MM)
    assert " mm in tray " in out.stdout, out.stdout
    out = d2ctl(server, "--json", "watch", "--frame", "tray", "--count", "1")
    assert out.returncode == 0, out.stderr
    state = json.loads(out.stdout)
    assert state["tcp_frame"] == "tray"
    assert_near((state["tcp"]["x_mm"], state["tcp"]["y_mm"]), (-10, 4),
                TRACK_MM)
    out = d2ctl(server, "move", "path", "0", "4", "0", "0", "--frame", "tray",
                "--blend", "1")
    assert out.returncode == 0, out.stdout + out.stderr
    tcp = to_robot(tray, (0, 0))
    assert_near(measured_o(robot), (tcp[0], tcp[1] - 5), TRACK_MM)
    # From (0, 0) about (0, 5) in the tray, half a turn: (0, 10).
    out = d2ctl(server, "move", "circle", "0", "5", "--frame", "tray",
                "--sweep", str(math.pi))
    assert out.returncode == 0, out.stdout + out.stderr
    tcp = to_robot(tray, (0, 10))
    assert_near(measured_o(robot), (tcp[0], tcp[1] - 5), TRACK_MM)
    out = d2ctl(server, "move", "joints", "--point", "here")
    assert out.returncode == 0, out.stdout + out.stderr
    here = robot.point("here").tool
    assert_near(measured_o(robot), (here.x_mm, here.y_mm), TRACK_MM)
    # Plans too.
    out = d2ctl(server, "--json", "plan", "line", "--point", "t2")
    assert out.returncode == 0, out.stderr
    end = json.loads(out.stdout)["samples"][-1]["tool"]["position"]
    assert_near((end["x_mm"], end["y_mm"]), o, 1e-6)

    # Refusals: no target, both, unknown names.
    out = d2ctl(server, "move", "line")
    assert out.returncode == 2 and "--point" in out.stderr
    out = d2ctl(server, "move", "joints", "0.1")
    assert out.returncode == 2
    out = d2ctl(server, "move", "line", "0", "-150", "--point", "here")
    assert out.returncode == 2 and "not both" in out.stderr
    out = d2ctl(server, "move", "line", "--point", "nope")
    assert out.returncode == 5 and "NOT_FOUND" in out.stderr
    out = d2ctl(server, "move", "line", "0", "0", "--frame", "nowhere")
    assert out.returncode == 5 and "move.frame" in out.stderr
    out = d2ctl(server, "watch", "--frame", "nowhere", "--count", "1")
    assert out.returncode == 5 and "NOT_FOUND" in out.stderr
    out = d2ctl(server, "tool", "set", "nan", "0")
    assert out.returncode == 2


def test_pick_and_place_example_passes(server):
    """docs/operating.md's worked example: frames, a tool offset, taught
    points and path-synchronised gripper outputs on the simulated robot.
    The script checks its own results against the targets it commands."""
    import subprocess
    import sys
    from conftest import ROOT
    # The interpreter running the tests: with the wheel installed in a venv
    # the example imports that package, else build/python.
    out = subprocess.run(
        [sys.executable,
         str(ROOT / "client/python/examples/pick_and_place.py"),
         "--target", server.target],
        capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "PASS" in out.stdout
    assert "NOT FIRED" not in out.stdout


def test_output_events_through_python(robot):
    """An output event on a line fires where the path passes it: the record
    sample of the firing cycle is at or past its arc length, the one before
    is short of it (the line's own arc length: independent of the server's
    firing code)."""
    import math
    with robot.lease("pytest"):
        robot.enable()
        robot.move_line(0, -150, tool_speed_mm_per_s=50)
        done = robot.move_line(30, -150, tool_speed_mm_per_s=50,
                               events=[(3, True, 12.5)])
        assert len(done.output_events) == 1
        e = done.output_events[0]
        assert e.output == 3 and e.value and e.arc_length_mm == 12.5
        assert e.HasField("fire_offset")
        record = robot.record(done.motion_id)
        t = e.fire_offset.ToNanoseconds() * 1e-9
        times = [r.time_s for r in record.samples]
        k = min(range(len(times)), key=lambda i: abs(times[i] - t))
        assert abs(times[k] - t) < 1e-9
        s_fire = record.samples[k].planned_tool.position.x_mm
        s_before = record.samples[k - 1].planned_tool.position.x_mm
        assert 12.5 - 1e-6 <= s_fire <= 12.5 + 0.25
        assert s_before < 12.5
        assert math.isclose(record.samples[-1].planned_tool.position.x_mm, 30,
                            abs_tol=1e-6)


def test_d2ctl_move_with_output_events(server):
    """d2ctl move --event: the motion's events are printed with where and
    when they fired; a malformed one is a usage error and nothing moves."""
    assert d2ctl(server, "enable").returncode == 0
    assert d2ctl(server, "move", "line", "0", "-150").returncode == 0
    out = d2ctl(server, "move", "path", "20", "-150", "20", "-160",
                "--speed", "50", "--event", "2=1@5", "--event", "2=0@wp0",
                "--event", "3=1@wp1")
    assert out.returncode == 0, out.stdout + out.stderr
    lines = [l for l in out.stdout.splitlines() if l.startswith("output ")]
    # Sorted by arc length: 5 mm, the corner at 20 mm, the end at 30 mm.
    assert [l.split(": ")[0] for l in lines] == [
        "output 2 -> 1 at s = 5.000 mm", "output 2 -> 0 at s = 20.000 mm",
        "output 3 -> 1 at s = 30.000 mm"], out.stdout
    assert all("fired at" in l for l in lines), out.stdout
    bad = d2ctl(server, "move", "line", "10", "-150", "--event", "2=on@5")
    assert bad.returncode == 2
    assert "OUTPUT=VALUE@S" in bad.stderr
