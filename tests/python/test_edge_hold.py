"""Issue 20 through the real server: a robot that a jog parked at an edge
can always be moved back inside, and never further out. The reported case
(default simulator: a line to (x0, -150), a Cartesian jog at fraction -1 on
y for 4 s, then a line to (-40, -150) at 40 mm/s; x0 = 15 was refused with
"cannot certify the path beyond s = 0 mm ... within 1e-06 mm of the theta1
lower limit") and the seven starting points reported beside it. Truth: the
edge the jog names, the configured joint limits (GetRobotInfo), the
documented hold margin (docs/motion.md "Edges"), the status codes."""

import math
import time

import pytest

import d2delta

# docs/motion.md "Edges": the service's holds land at least this far inside
# a joint limit (core/include/d2delta/core/edges.h).
HOLD_MARGIN_RAD = 1e-5


def jog_down_to_the_edge(robot, seconds=4.0):
    """The reported jog: Cartesian, fraction -1 on y, for `seconds`; returns
    the jog's result (its last limit, where it came to rest)."""
    with robot.jog("cartesian") as jog:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            jog.set(0.0, -1.0)
            time.sleep(0.05)
    return jog.result


def joint_clearance(info, joints):
    """Least distance (rad) of the joints from the configured limits."""
    lim = info.geometry.limits
    return min(joints.theta1_rad - lim.theta1_min_rad,
               lim.theta1_max_rad - joints.theta1_rad,
               joints.theta4_rad - lim.theta4_min_rad,
               lim.theta4_max_rad - joints.theta4_rad)


@pytest.fixture
def enabled(robot):
    with robot.lease("pytest-edge-hold") as lease:
        robot.enable()
        yield robot
        assert lease.error is None


@pytest.mark.parametrize("x0", [15.0, 20.0, 20.2, 25.0, -20.0, 5.0, 10.0,
                                30.0])
def test_a_jog_held_at_the_edge_can_always_be_driven_back_by_a_line(
        enabled, x0):
    robot = enabled
    robot.move_line(x0, -150)
    held = jog_down_to_the_edge(robot)
    assert held.limit_holds >= 1 and held.last_limit, held
    # The jog names the way out: a unit direction in its axes (x, y here)
    # with a component up, away from the lower edge.
    way_out = held.last_limit_inward
    assert abs(math.hypot(way_out.axis1, way_out.axis2) - 1) < 1e-6, held
    assert way_out.axis2 > 0, held
    # Where it rests is where our forward kinematics says, inside the joint
    # limits by the hold margin.
    fk = robot.fk(held.final_joints.theta1_rad,
                  held.final_joints.theta4_rad).tool
    assert math.hypot(fk.x_mm - held.final_tool.x_mm,
                      fk.y_mm - held.final_tool.y_mm) < 1e-6
    assert joint_clearance(robot.info(), held.final_joints) >= \
        HOLD_MARGIN_RAD * (1 - 1e-6)

    # Further out (5 mm further down): refused, naming the edge and the way
    # back in, and the robot does not move.
    x, y = held.final_tool.x_mm, held.final_tool.y_mm
    before = robot.state().commanded_joints
    with pytest.raises(d2delta.OutOfRangeError) as refused:
        robot.move_line(x, y - 5, tool_speed_mm_per_s=40)
    assert refused.value.metadata.get("edge") == held.last_limit, \
        refused.value
    inward = [float(v) for v in refused.value.metadata["inward"].split(",")]
    assert abs(math.hypot(*inward) - 1) < 1e-2
    assert inward[1] > 0, inward  # back up is inward from the lower edge
    # The jog's way out describes where it came to rest: the same direction
    # the refusal names there.
    assert way_out.axis1 * inward[0] + way_out.axis2 * inward[1] > 0.999, \
        (way_out, inward)
    assert "leaving it is free inward" in str(refused.value)
    assert robot.state().commanded_joints == before

    # The preview and the certified check agree with the move: inward is
    # free from the hold point.
    plan = robot.plan(line=(-40, -150), tool_speed_mm_per_s=40)
    assert plan.duration.ToNanoseconds() > 0
    assert robot.check_segment((x, y), (-40, -150)).inside

    # The reported move: back to (-40, -150) at 40 mm/s, accepted and done.
    status = robot.move_line(-40, -150, tool_speed_mm_per_s=40)
    assert status.outcome == 3  # SUCCEEDED
    q = robot.state().commanded_joints
    end = robot.fk(q.theta1_rad, q.theta4_rad).tool
    assert math.hypot(end.x_mm + 40, end.y_mm + 150) < 1e-6


def test_a_joint_move_from_a_held_joint_limit_is_free_inward_only(enabled):
    robot = enabled
    robot.move_line(15, -150)
    held = jog_down_to_the_edge(robot)
    assert held.last_limit == "theta1 lower limit", held
    q = held.final_joints
    # Further past the limit: refused, naming the limit and the free way.
    with pytest.raises(d2delta.OutOfRangeError) as refused:
        robot.move_joints(q.theta1_rad - 0.05, q.theta4_rad)
    assert refused.value.metadata.get("edge") == "theta1 lower limit"
    assert refused.value.metadata.get("inward") == "theta1+"
    # Inward: accepted, and done.
    status = robot.move_joints(q.theta1_rad + 0.2, q.theta4_rad)
    assert status.outcome == 3  # SUCCEEDED


def test_d2ctl_names_the_way_out_of_the_edge_a_jog_held_at(server, robot):
    import re
    import subprocess

    from conftest import BUILD
    with robot.lease("pytest-edge-hold"):  # d2ctl takes a lease of its own
        robot.enable()
        robot.move_line(0, -150)
    # theta1 up at full jog speed (0.4 rad/s) for 3 s: into its upper limit.
    out = subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                          server.target, "jog", "joint", "--axis1", "1",
                          "--fraction", "1", "--for", "3"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    assert "last: theta1 upper limit" in out.stdout, out.stdout
    way = re.search(r"the way out: axis1 ([-+.\d]+), axis2 ([-+.\d]+)",
                    out.stdout)
    assert way, out.stdout
    # Straight back down theta1, theta4 untouched.
    assert float(way.group(1)) == pytest.approx(-1.0, abs=1e-3)
    assert float(way.group(2)) == pytest.approx(0.0, abs=1e-3)


def test_the_way_out_of_a_cartesian_jog_is_in_its_work_frame(enabled):
    """A frame turned a quarter: its -x is the robot's -y, so jogging along
    its -x runs into the lower edge, and the way out, given in the frame's
    axes, points along its +x (the robot's +y)."""
    robot = enabled
    robot.move_line(15, -150)
    robot.set_frame("quarter-edge", 0, -155, math.pi / 2, replace=True)
    with robot.jog("cartesian", frame="quarter-edge") as jog:
        end = time.monotonic() + 4
        while time.monotonic() < end:
            jog.set(-1.0, 0.0)
            time.sleep(0.05)
    held = jog.result
    assert held.last_limit, held
    way_out = held.last_limit_inward
    # In the robot frame (jog straight down) the way out points up; turned
    # into the frame, that is its +x.
    assert way_out.axis1 > 0, held
