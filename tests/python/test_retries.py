"""Safe retries (AIP-155) through a real d2deltad: a move whose answer is
late (DebugService.DelayReplies: the move has started, the reply is held
back past the client's deadline) is retried with the same request_id and the
retry finds the first motion; the robot moves once. Truth: the motions the
server lists, the motion's own id, the tool's end point."""

import time
import uuid

import grpc
import pytest

from conftest import ServerProcess

import d2delta
from d2delta.v1 import cell_service_pb2 as c
from d2delta.v1 import debug_service_pb2 as d
from d2delta.v1 import motion_service_pb2 as m


def delay_next(robot, method, seconds, count=1):
    robot._debug.DelayReplies(d.DelayRepliesRequest(
        method=method, delay={"seconds": int(seconds),
                              "nanos": int(seconds % 1 * 1e9)},
        count=count), timeout=5)


def motion_ids(robot):
    return [x.motion_id for x in robot.motions()]


def test_a_move_whose_answer_was_lost_moves_once(robot):
    with robot.lease("pytest-retry"):
        robot.enable()
        robot.move_line(-20, -150)
        before = motion_ids(robot)
        rid = str(uuid.uuid4())
        request = m.MoveLinearRequest(
            lease_id=robot._lease_id, request_id=rid,
            move=m.LinearMove(target={"x_mm": 20, "y_mm": -150}),
            limits=m.MotionLimits(tool_speed_mm_per_s=40))
        delay_next(robot, "MoveLinear", 1.5)
        with pytest.raises(grpc.RpcError) as e:
            robot._motion.MoveLinear(request, timeout=0.5)
        assert e.value.code() == grpc.StatusCode.DEADLINE_EXCEEDED
        # The move started although its answer never came.
        started = [i for i in motion_ids(robot) if i not in before]
        assert len(started) == 1
        # The retry gets that motion, and starts none.
        retried = robot._motion.MoveLinear(request, timeout=5).motion
        assert retried.motion_id == started[0]
        again = robot._motion.MoveLinear(request, timeout=5).motion
        assert again.motion_id == started[0]
        assert robot.wait(started[0]).outcome == m.MOTION_OUTCOME_SUCCEEDED
        assert [i for i in motion_ids(robot) if i not in before] == started
        assert robot.state().tool.x_mm == pytest.approx(20, abs=0.05)
        # The same id with another request is refused, by name.
        other = m.MoveLinearRequest()
        other.CopyFrom(request)
        other.move.target.x_mm = 10
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot._call(robot._motion.MoveLinear, other)
        assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
        assert e.value.reason is d2delta.ErrorReason.REQUEST_ID_REUSED
        assert e.value.field == "request_id"
        # A retried arc of two turns runs its two turns once.
        arc_id = str(uuid.uuid4())
        first = robot.move_arc((-10, -150), turns=2, wait=False,
                               request_id=arc_id, tool_speed_mm_per_s=100)
        second = robot.move_arc((-10, -150), turns=2, wait=False,
                                request_id=arc_id, tool_speed_mm_per_s=100)
        assert second.motion_id == first.motion_id
        robot.wait(first.motion_id)


def test_a_failed_call_may_run_again_with_its_id(robot):
    with robot.lease("pytest-retry-fail"):
        robot.disable()
        deadline = time.monotonic() + 5
        while robot.state().controller_state != m.CONTROLLER_STATE_DISABLED:
            assert time.monotonic() < deadline
            time.sleep(0.01)
        rid = str(uuid.uuid4())
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.move_line(0, -150, request_id=rid)
        assert e.value.reason is d2delta.ErrorReason.NOT_ENABLED
        robot.enable()
        # It had no effect, so the retry runs it (and is then remembered).
        done = robot.move_line(0, -150, request_id=rid)
        assert done.outcome == m.MOTION_OUTCOME_SUCCEEDED
        assert robot.move_line(0, -150, request_id=rid).motion_id == \
            done.motion_id


def test_a_persisted_call_is_answered_alike_after_a_restart(tmp_path):
    state = tmp_path / "state"
    first = ServerProcess(state_dir=state)
    rid = str(uuid.uuid4())
    request = c.CreateTaughtPointRequest(
        point_id="retry-home", joints={"theta1_rad": 0.1, "theta4_rad": -0.1},
        request_id=rid)
    try:
        with d2delta.connect(first.target) as robot:
            made = robot._cell.CreateTaughtPoint(request, timeout=5).point
            # Without its id, the same request is a second create: refused.
            bare = c.CreateTaughtPointRequest()
            bare.CopyFrom(request)
            bare.request_id = ""
            with pytest.raises(grpc.RpcError) as e:
                robot._cell.CreateTaughtPoint(bare, timeout=5)
            assert e.value.code() == grpc.StatusCode.ALREADY_EXISTS
    finally:
        first.stop()
    again = ServerProcess(state_dir=state)
    try:
        with d2delta.connect(again.target) as robot:
            retried = robot._cell.CreateTaughtPoint(request, timeout=5).point
            assert retried == made
            assert [p.point_id for p in robot.points()] == ["retry-home"]
    finally:
        again.stop()
