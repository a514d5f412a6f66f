"""Following and cancelling motions through a real d2deltad (issue 17):
GetRobotState, CancelMotion, WatchMotion with progress, ListMotions and the
pagination of every List call, and stop categories that cannot be misread.
Truth: the line's own geometry (a straight line at y = -150, its length),
the server's forward kinematics, ids in the order they were given."""

import math
import time

import grpc
import pytest

import d2delta
from d2delta.v1 import motion_service_pb2 as m
from d2delta.v1 import motion_service_pb2_grpc as mg
from d2delta.v1 import cell_service_pb2 as c


def wait_state(robot, state, timeout_s=5.0):
    deadline = time.monotonic() + timeout_s
    while robot.state().controller_state != state:
        assert time.monotonic() < deadline, f"never reached {state}"
        time.sleep(0.01)


def test_get_robot_state_is_one_state_message(robot):
    s = robot.state()
    assert s.cycle > 0
    assert s.controller_state in (m.CONTROLLER_STATE_DISABLED,
                                  m.CONTROLLER_STATE_IDLE)
    # The tool is FK of the measured joints (the server's own kinematics,
    # called separately).
    fk = robot.fk(s.measured_joints.theta1_rad, s.measured_joints.theta4_rad)
    assert s.tool.x_mm == pytest.approx(fk.tool.x_mm, abs=1e-9)
    assert s.tool.y_mm == pytest.approx(fk.tool.y_mm, abs=1e-9)
    later = robot.state()
    assert later.cycle > s.cycle  # a fresh read, not a cached one
    with pytest.raises(d2delta.D2DeltaError) as e:
        robot.state(frame="no-such-frame")
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    assert e.value.reason is d2delta.ErrorReason.UNKNOWN_NAME


def test_cancel_stops_only_the_motion_it_names(robot):
    with robot.lease("pytest-cancel"):
        robot.enable()
        robot.move_line(-30, -150)
        first = robot.move_line(30, -150, tool_speed_mm_per_s=20, wait=False)
        time.sleep(0.5)
        r = robot.cancel(first.motion_id)
        assert r.cancelled and r.request_cycle > 0
        done = robot.wait(first.motion_id, check=False)
        assert done.outcome == m.MOTION_OUTCOME_STOPPED
        assert done.end_reason == "stop requested"
        assert done.progress.phase == m.MOTION_PHASE_ENDED
        assert 0.0 < done.progress.fraction < 1.0
        # At rest on the line, short of its end; category 2: still enabled.
        wait_state(robot, m.CONTROLLER_STATE_IDLE)
        here = robot.state().tool
        assert here.y_mm == pytest.approx(-150.0, abs=0.05)
        assert -30.0 < here.x_mm < 30.0
        # Once it ended, a cancel is a no-op that returns the final status.
        again = robot.cancel(first.motion_id, category=0)
        assert not again.cancelled and again.request_cycle == 0
        assert again.motion.outcome == m.MOTION_OUTCOME_STOPPED
        assert robot.state().controller_state == m.CONTROLLER_STATE_IDLE
        # A late cancel of a preempted motion cannot reach its successor.
        second = robot.move_line(-30, -150, tool_speed_mm_per_s=20,
                                 wait=False)
        third = robot.move_line(-20, -150, preempt=True, wait=False)
        assert robot.wait(second.motion_id, check=False).outcome == \
            m.MOTION_OUTCOME_PREEMPTED
        assert not robot.cancel(second.motion_id, category=0).cancelled
        assert robot.wait(third.motion_id).outcome == \
            m.MOTION_OUTCOME_SUCCEEDED
        assert robot.state().controller_state == m.CONTROLLER_STATE_IDLE
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.cancel(10**12)
        assert e.value.reason is d2delta.ErrorReason.UNKNOWN_ID


def test_watch_motion_reports_progress_until_the_end(robot):
    with robot.lease("pytest-watch"):
        robot.enable()
        robot.move_line(-20, -150)
        started = robot.move_line(20, -150, tool_speed_mm_per_s=40,
                                  events=[(1, True, 10.0)], wait=False)
        messages = list(robot.follow(started.motion_id, interval_s=0.02))
    assert len(messages) >= 5, len(messages)  # ~1 s at 20 ms
    last = messages[-1]
    assert last.outcome == m.MOTION_OUTCOME_SUCCEEDED
    assert last.progress.phase == m.MOTION_PHASE_ENDED
    assert last.progress.fraction == 1.0
    assert last.progress.time_remaining.ToNanoseconds() == 0
    # The line's length, 40 mm, in every message; progress only grows.
    done = []
    for msg in messages:
        p = msg.progress
        assert p.length_total == pytest.approx(40.0, abs=1e-9)
        assert p.length_done == pytest.approx(p.fraction * p.length_total,
                                              abs=1e-9)
        assert 0.0 <= p.fraction <= 1.0
        done.append(p.length_done)
    assert done == sorted(done)
    assert any(0.0 < d < 40.0 for d in done)
    moving = [msg for msg in messages
              if msg.progress.phase == m.MOTION_PHASE_MOVING]
    assert moving
    for msg in moving:  # plan time left and done add up to the plan
        p = msg.progress
        total = msg.planned_duration.ToNanoseconds()
        assert abs(p.elapsed.ToNanoseconds() +
                   p.time_remaining.ToNanoseconds() - total) <= 1000
    # The output event at 10 mm: a message shows it fired, and none before
    # 10 mm of progress does.
    fired = [msg for msg in messages
             if msg.output_events[0].HasField("fire_offset")]
    assert fired and fired[-1] is last
    for msg in messages:
        if msg.progress.length_done < 10.0 - 1e-6:
            assert not msg.output_events[0].HasField("fire_offset")
    # Watching a motion that already ended: its final status, once.
    again = list(robot.follow(started.motion_id))
    assert len(again) == 1 and again[0].outcome == m.MOTION_OUTCOME_SUCCEEDED


def test_list_motions_pages_newest_first(server):
    with d2delta.connect(server.target) as robot:
        with robot.lease("pytest-list"):
            robot.enable()
            ids = [robot.move_line(x, -150).motion_id
                   for x in (-6, -3, 0, 3, 6)]
        stub = mg.MotionServiceStub(robot._channel)
        everything = stub.ListMotions(m.ListMotionsRequest(), timeout=5)
        assert everything.next_page_token == ""
        all_ids = [x.motion_id for x in everything.motions]
        assert all_ids == sorted(all_ids, reverse=True)
        assert all_ids[:5] == ids[::-1]
        pages, token = [], ""
        while True:
            page = stub.ListMotions(m.ListMotionsRequest(
                page_size=2, page_token=token), timeout=5)
            assert len(page.motions) <= 2
            pages.append([x.motion_id for x in page.motions])
            token = page.next_page_token
            if not token:
                break
        assert [i for p in pages for i in p] == all_ids
        assert all(len(p) == 2 for p in pages[:-1])
        # A motion made between pages shifts no boundary.
        first = stub.ListMotions(m.ListMotionsRequest(page_size=2), timeout=5)
        with robot.lease("pytest-list"):
            robot.enable()
            newest = robot.move_line(0, -150).motion_id
        second = stub.ListMotions(m.ListMotionsRequest(
            page_size=2, page_token=first.next_page_token), timeout=5)
        assert [x.motion_id for x in second.motions] == all_ids[2:4]
        assert newest > all_ids[0]
        assert [x.motion_id for x in robot.motions(page_size=3)][:6] == \
            [newest] + all_ids[:5]
        for bad in ("garbage", "bW90aW9ucy94", first.next_page_token[:-2]):
            with pytest.raises(grpc.RpcError) as e:
                stub.ListMotions(m.ListMotionsRequest(page_token=bad),
                                 timeout=5)
            assert e.value.code() == grpc.StatusCode.INVALID_ARGUMENT, bad
            assert "page_token" in e.value.details()
        with pytest.raises(grpc.RpcError) as e:
            stub.ListMotions(m.ListMotionsRequest(page_size=-1), timeout=5)
        assert e.value.code() == grpc.StatusCode.INVALID_ARGUMENT
        # One list's token is refused by another.
        with pytest.raises(grpc.RpcError) as e:
            robot._cell.ListTaughtPoints(c.ListTaughtPointsRequest(
                page_token=first.next_page_token), timeout=5)
        assert e.value.code() == grpc.StatusCode.INVALID_ARGUMENT


def test_taught_points_page_by_name_across_a_deletion(robot):
    names = [f"page-{i}" for i in range(7)]
    for i, name in enumerate(names):
        robot.teach(name, joints=(0.01 * i, -0.01 * i))
    first = robot._cell.ListTaughtPoints(
        c.ListTaughtPointsRequest(page_size=3), timeout=5)
    got = [p.point_id for p in first.points]
    assert got == sorted(got) and len(got) == 3
    # Deleting an item of the first page moves nothing on the next.
    robot._cell.DeleteTaughtPoint(c.DeleteTaughtPointRequest(
        point_id=got[0]), timeout=5)
    rest, token = [], first.next_page_token
    while token:
        page = robot._cell.ListTaughtPoints(c.ListTaughtPointsRequest(
            page_size=3, page_token=token), timeout=5)
        rest += [p.point_id for p in page.points]
        token = page.next_page_token
    everything = [p.point_id for p in robot._cell.ListTaughtPoints(
        c.ListTaughtPointsRequest(), timeout=5).points]
    assert got[1:] + rest == everything
    assert set(names) - {got[0]} <= set(everything)


def test_stop_categories_are_named_and_a_stop_is_never_refused(robot):
    # No wire number is the number of its category (issue 17).
    for value in m.StopCategory.DESCRIPTOR.values:
        assert not any(ch.isdigit() for ch in value.name), value.name
    assert m.STOP_CATEGORY_CONTROLLED_HOLD == 3
    stub = mg.MotionServiceStub(robot._channel)
    with robot.lease("pytest-stop"):
        robot.enable()
        robot.move_line(-20, -150)
        # Unset, and a number no value has: a controlled hold, powered.
        for category, target in ((m.STOP_CATEGORY_UNSPECIFIED, 20), (7, -20)):
            moving = robot.move_line(target, -150, tool_speed_mm_per_s=20,
                                     wait=False)
            time.sleep(0.3)
            stub.Stop(m.StopRequest(category=category), timeout=5)
            done = robot.wait(moving.motion_id, check=False)
            assert done.outcome == m.MOTION_OUTCOME_STOPPED
            wait_state(robot, m.CONTROLLER_STATE_IDLE)
        # CONTROLLED_POWER_OFF (category 1): brakes, then powers off.
        moving = robot.move_line(20, -150, tool_speed_mm_per_s=20, wait=False)
        time.sleep(0.3)
        stub.Stop(m.StopRequest(category=m.STOP_CATEGORY_CONTROLLED_POWER_OFF),
                  timeout=5)
        assert robot.wait(moving.motion_id, check=False).outcome == \
            m.MOTION_OUTCOME_STOPPED
        wait_state(robot, m.CONTROLLER_STATE_DISABLED)


def test_going_where_the_tool_already_is_succeeds_at_once(robot):
    """A line, a path of one point and a joint move to the current pose are
    motions of length 0 that succeed, with a record; a full circle from
    there still runs."""
    with robot.lease("pytest-stay"):
        robot.enable()
        robot.move_line(12, -150)
        wait_state(robot, m.CONTROLLER_STATE_IDLE)
        q = robot.state().commanded_joints
        # Exactly the tool point the next plan starts from (FK of the
        # commanded joints, the server's own kinematics).
        here = robot.fk(q.theta1_rad, q.theta4_rad).tool
        for move in (lambda: robot.move_line(here.x_mm, here.y_mm),
                     lambda: robot.move_line(here.x_mm + 1e-4, here.y_mm),
                     lambda: robot.move_path([(here.x_mm, here.y_mm)]),
                     lambda: robot.move_joints(q.theta1_rad, q.theta4_rad)):
            done = move()
            assert done.outcome == m.MOTION_OUTCOME_SUCCEEDED
            assert done.progress.length_total == 0.0
            assert done.progress.fraction == 1.0
            record = robot.record(done.motion_id)
            assert record.motion.motion_id == done.motion_id
            after = robot.state().commanded_joints
            assert after.theta1_rad == q.theta1_rad
            assert after.theta4_rad == q.theta4_rad
        circle = robot.move_circle((here.x_mm, here.y_mm + 5), radius_mm=5,
                                   start_angle_rad=-math.pi / 2, turns=1)
        assert circle.outcome == m.MOTION_OUTCOME_SUCCEEDED
        assert circle.progress.length_total == pytest.approx(
            2 * math.pi * 5, rel=1e-9)


def test_an_admin_takes_the_lease_over_and_the_holder_is_told(server):
    """Without authentication every caller may take it over (with tokens it
    is admin-only: test_security's role walk)."""
    with d2delta.connect(server.target) as operator, \
            d2delta.connect(server.target) as admin:
        with operator.lease("cell-plc"):
            operator.enable()
            operator.move_line(-20, -150)
            moving = operator.move_line(20, -150, tool_speed_mm_per_s=20,
                                        wait=False)
            time.sleep(0.3)
            # A bad take-over request stops nothing.
            with pytest.raises(d2delta.D2DeltaError) as e:
                admin.take_over_lease("")
            assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
            assert operator.motion(moving.motion_id).outcome == \
                m.MOTION_OUTCOME_RUNNING
            with admin.take_over_lease("integrator") as taken:
                assert taken.previous_holder == "cell-plc"
                done = admin.wait(moving.motion_id, check=False)
                assert done.outcome == m.MOTION_OUTCOME_STOPPED
                assert done.end_reason == "lease taken"
                wait_state(admin, m.CONTROLLER_STATE_IDLE)  # category 2
                assert admin.state().lease_holder == "integrator"
                with pytest.raises(d2delta.D2DeltaError) as e:
                    operator.move_line(0, -150)
                assert e.value.reason is d2delta.ErrorReason.LEASE_TAKEN
                assert e.value.metadata["holder"] == "integrator"
                # The new holder moves.
                assert admin.move_line(0, -150).outcome == \
                    m.MOTION_OUTCOME_SUCCEEDED


def test_d2ctl_lists_cancels_and_prints_reasons(server, robot):
    import json
    import subprocess
    from conftest import BUILD

    def d2ctl(*args):
        return subprocess.run([str(BUILD / "bin" / "d2ctl"), *args,
                               "--target", server.target],
                              capture_output=True, text=True, timeout=30)

    with robot.lease("pytest-d2ctl"):
        robot.enable()
        done = robot.move_line(3, -150)
    out = d2ctl("motions", "--json")
    assert out.returncode == 0, out.stderr
    listed = json.loads(out.stdout)["motions"]
    assert int(listed[0]["motion_id"]) == done.motion_id
    assert listed[0]["outcome"] == "MOTION_OUTCOME_SUCCEEDED"
    out = d2ctl("cancel", str(done.motion_id))
    assert out.returncode == 0, out.stderr
    assert "had already ended (MOTION_OUTCOME_SUCCEEDED)" in out.stdout
    out = d2ctl("cancel", "987654321")
    assert out.returncode == 5
    assert "(reason UNKNOWN_ID; field=motion_id; value=987654321)" in \
        out.stderr, out.stderr
