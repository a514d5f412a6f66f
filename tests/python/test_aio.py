"""d2delta.aio against a real server: the sync Robot's calls awaited, with
the same results (the paper's reference values, docs/paper-notes.md), the
same errors, a lease with its heartbeat task, moves with wait, the state
and motion streams as async iterators, a jog as an async context manager,
cell and calibration calls."""

import asyncio
import math

import numpy as np
import pytest

import d2delta
import d2delta.aio
from d2delta.v1 import motion_service_pb2 as m
from d2delta.v1 import types_pb2 as types


def run(coro):
    return asyncio.run(asyncio.wait_for(coro, 120))  # a hang guard


def test_kinematics_match_the_reference_values(server):
    async def main():
        async with d2delta.aio.connect(server.target) as robot:
            pose = await robot.fk(0.2, -0.1)
            assert pose.tool.x_mm == pytest.approx(-4.801082059, abs=1e-8)
            assert pose.tool.y_mm == pytest.approx(-124.382498598, abs=1e-8)
            q = await robot.ik(10, -150)
            assert q.theta1_rad == pytest.approx(-0.367604772570, abs=1e-11)
            assert q.theta4_rad == pytest.approx(0.202245426175, abs=1e-11)
            assert len(await robot.ik_all(10, -150)) == 4
            batch = await robot.batch_ik(np.array([10.0, 0.0]),
                                         [-150.0, -155.0])
            assert batch.theta1_rad.dtype == np.float64
            assert batch.theta1_rad[1] == pytest.approx(-0.357538958623,
                                                        abs=1e-11)
            chunks = [([10.0], [-150.0]), ([0.0], [-300.0])]
            answers = [a async for a in robot.stream_ik(chunks)]
            assert list(answers[1].statuses) == [types.POINT_STATUS_UNREACHABLE]
            assert (await robot.info()).build.version == d2delta.__version__
            assert await robot.health() == "SERVING"
            with pytest.raises(d2delta.BeyondReachError):
                await robot.ik(0, -300)
    run(main())


def test_lease_enable_move_watch_and_follow(server):
    async def main():
        async with d2delta.aio.connect(server.target) as robot:
            async with robot.lease("pytest-aio") as lease:
                assert lease.lease_id
                await robot.enable()
                done = await robot.move_line(0, -150)
                assert done.outcome == m.MOTION_OUTCOME_SUCCEEDED
                state = await robot.state()
                assert state.tool.x_mm == pytest.approx(0, abs=0.05)
                assert state.tool.y_mm == pytest.approx(-150, abs=0.05)
                started = await robot.move_line(0, -160, wait=False,
                                                tool_speed_mm_per_s=20)
                statuses = [s async for s in robot.follow(started.motion_id,
                                                          interval_s=0.05)]
                assert statuses[-1].outcome == m.MOTION_OUTCOME_SUCCEEDED
                states = []
                async for s in robot.watch(0.01):
                    states.append(s)
                    if len(states) == 5:
                        break
                assert len(states) == 5
                started = await robot.move_line(0, -170, wait=False,
                                                tool_speed_mm_per_s=10)
                await robot.stop()
                with pytest.raises(d2delta.MotionFailedError) as e:
                    await robot.wait(started.motion_id)
                assert e.value.status.motion_id == started.motion_id
    run(main())


def test_jog_moves_by_hand(server):
    async def main():
        async with d2delta.aio.connect(server.target) as robot:
            async with robot.lease("pytest-aio-jog"):
                await robot.enable()
                await robot.move_line(0, -150)
                async with robot.jog(fractions=(0.5, 0.0)) as jog:
                    # Count state messages, not seconds: until it moved.
                    async for s in robot.watch(0.01):
                        if s.tool.x_mm > 1.0:
                            break
                    jog.stop()
                assert jog.result is not None
                assert jog.result.final_tool.x_mm > 1.0
                assert abs(jog.result.final_tool.y_mm + 150) < 0.5
    run(main())


def test_lease_loss_by_take_over_is_reported(server):
    async def main():
        lost = asyncio.Event()
        errors = []

        def on_lost(error):
            errors.append(error)
            lost.set()

        async with d2delta.aio.connect(server.target) as robot, \
                d2delta.aio.connect(server.target) as admin:
            async with robot.lease("pytest-aio-victim", ttl_s=0.6,
                                   on_lost=on_lost):
                async with admin.take_over_lease("pytest-aio-admin"):
                    await lost.wait()
                    with pytest.raises(d2delta.LeaseLostError) as e:
                        await robot.enable()
                    assert e.value is errors[0]
                    assert e.value.reason is d2delta.ErrorReason.LEASE_TAKEN
    run(main())


def test_cell_and_calibration_calls(server):
    async def main():
        async with d2delta.aio.connect(server.target) as robot:
            frame = await robot.set_frame("aio-tray", 10, -160, math.pi / 2,
                                          replace=True)
            assert frame.frame_id == "aio-tray"
            assert "aio-tray" in [f.frame_id for f in await robot.frames()]
            await robot.delete_frame("aio-tray")
            point = await robot.teach("aio-home", joints=(0.1, -0.1),
                                      replace=True)
            assert point.joints.theta1_rad == pytest.approx(0.1)
            await robot.delete_point("aio-home")
            versions = await robot.calibrations()
            assert versions[0].version == 0
            with pytest.raises(d2delta.NotFoundError):
                await robot.point("aio-nowhere")
    run(main())


def test_docstrings_are_the_sync_clients():
    assert d2delta.aio.Robot.fk.__doc__ == d2delta.Robot.fk.__doc__
    assert d2delta.aio.Robot.move_line.__doc__ == d2delta.Robot.move_line.__doc__
    assert d2delta.aio.Robot.teach.__doc__ == d2delta.Robot.teach.__doc__


def test_the_package_docstring_example_runs(server):
    # The example of d2delta.aio's docstring, against this server.
    lines = [line[4:] for line in d2delta.aio.__doc__.splitlines()
             if line.startswith("    ")]
    code = "\n".join(lines).replace(
        "d2delta.aio.connect()", f"d2delta.aio.connect({server.target!r})")
    assert "asyncio.run(main())" in code
    namespace = {}
    exec(code.replace("asyncio.run(main())", ""), namespace)
    run(namespace["main"]())


def test_record_csv_writes_what_the_sync_clients_writes(server, tmp_path):
    async def main():
        async with d2delta.aio.connect(server.target) as robot:
            async with robot.lease("pytest-aio-csv"):
                await robot.enable()
                done = await robot.move_line(5, -150)
            rows = await robot.record_csv(done.motion_id, tmp_path / "a.csv")
            return done.motion_id, rows
    motion_id, rows = run(main())
    with d2delta.connect(server.target) as robot:
        assert robot.record_csv(motion_id, tmp_path / "s.csv") == rows
    assert len(rows) > 0
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "s.csv").read_text()
