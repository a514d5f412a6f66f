"""Batch calls take lists or numpy arrays and return numpy arrays (float64;
statuses int32). Truth: the paper's reference values, the round trip FK of
IK (the points themselves) and the scalar calls."""

import asyncio
import math

import numpy as np
import pytest

import d2delta
import d2delta.aio
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2 as w


def test_batch_ik_takes_arrays_and_returns_arrays(robot):
    x = np.array([10.0, 0.0, 0.0])
    y = np.array([-150.0, -155.0, -300.0])
    t1, t4, statuses = robot.batch_ik(x, y)
    for a in (t1, t4):
        assert isinstance(a, np.ndarray) and a.dtype == np.float64
        assert a.shape == (3,)
    assert statuses.dtype == np.int32
    assert list(statuses) == [types.POINT_STATUS_OK, types.POINT_STATUS_OK,
                              types.POINT_STATUS_UNREACHABLE]
    assert t1[0] == pytest.approx(-0.367604772570, abs=1e-11)
    assert t4[0] == pytest.approx(0.202245426175, abs=1e-11)
    assert t1[1] == pytest.approx(-t4[1]) == pytest.approx(-0.357538958623)


def test_fk_of_ik_gives_the_points_back(robot):
    angles = np.linspace(0, 2 * math.pi, 200, endpoint=False)
    x = 20 * np.cos(angles)
    y = -155 + 20 * np.sin(angles)
    ik = robot.batch_ik(x, y)
    assert (ik.statuses == types.POINT_STATUS_OK).all()
    fk = robot.batch_fk(ik.theta1_rad, ik.theta4_rad)
    assert fk.x_mm.dtype == np.float64 and fk.statuses.dtype == np.int32
    np.testing.assert_allclose(fk.x_mm, x, atol=1e-9)
    np.testing.assert_allclose(fk.y_mm, y, atol=1e-9)
    # The paper's reference FK, through a plain list.
    one = robot.batch_fk([0.2], [-0.1])
    assert one.x_mm[0] == pytest.approx(-4.801082059, abs=1e-8)


def test_a_two_dimensional_array_is_refused_by_name(robot):
    with pytest.raises(ValueError, match="x_mm must be one-dimensional"):
        robot.batch_ik(np.zeros((2, 2)), [1.0, 2.0])


def test_stream_ik_takes_arrays(robot):
    chunks = [(np.array([10.0]), np.array([-150.0])),
              (np.array([0.0, 0.0]), np.array([-155.0, -300.0]))]
    answers = list(robot.stream_ik(chunks))
    assert answers[0].theta1_rad[0] == pytest.approx(-0.367604772570,
                                                     abs=1e-11)
    assert list(answers[1].statuses) == [types.POINT_STATUS_OK,
                                         types.POINT_STATUS_UNREACHABLE]


def test_workspace_grid_as_arrays_agrees_with_scalar_checks(robot):
    grid = robot.sample_workspace_grid((-140.0, -215.0, 140.0, -85.0), 10.0)
    rows, columns = grid.reachable.shape
    assert grid.response.rows == rows and grid.response.columns == columns
    assert grid.x_mm.shape == (columns,) and grid.y_mm.shape == (rows,)
    assert int(grid.reachable.sum()) == grid.reachable_cells > 0
    assert grid.cell_mm == pytest.approx(10.0)
    # Cell centres 10 mm apart, inside the region.
    np.testing.assert_allclose(np.diff(grid.x_mm), 10.0)
    np.testing.assert_allclose(np.diff(grid.y_mm), 10.0)
    # Where a solution exists the condition number is finite, else NaN.
    finite = np.isfinite(grid.condition_number)
    assert finite[grid.reachable].all()
    # Each cell agrees with CheckReachability of its centre.
    for i in range(0, rows, 3):
        for j in range(0, columns, 5):
            r = robot.reach(float(grid.x_mm[j]), float(grid.y_mm[i]))
            assert r.reachable == bool(grid.reachable[i, j])
            if not r.reachable:
                assert grid.failure[i, j] == r.failure
            else:
                assert grid.failure[i, j] == w.REACH_FAILURE_NONE


def test_results_unpack_like_before(robot):
    t1, t4, st = robot.batch_ik([10.0], [-150.0])
    assert isinstance(robot.batch_ik([10.0], [-150.0]), d2delta.IkBatch)
    assert t1.tolist() == pytest.approx([-0.367604772570])


def chunks_then_a_matrix():
    """A good chunk, then one that is not one-dimensional."""
    yield np.array([10.0]), np.array([-150.0])
    yield np.zeros((2, 2)), np.array([1.0, 2.0])


def check_the_matrix_is_named(answers, error):
    # The chunk before the bad one was answered; the error names the field
    # and its shape (not gRPC's UNKNOWN or a cancelled call).
    assert len(answers) == 1
    assert answers[0].theta1_rad[0] == pytest.approx(-0.367604772570,
                                                     abs=1e-11)
    assert "x_mm" in str(error) and "(2, 2)" in str(error)


def test_stream_ik_raises_a_bad_chunk_as_value_error_after_the_answers(robot):
    answers = []
    with pytest.raises(ValueError) as e:
        for batch in robot.stream_ik(chunks_then_a_matrix()):
            answers.append(batch)
    check_the_matrix_is_named(answers, e.value)


class ChunkSourceFailed(Exception):
    pass


def chunks_then_the_source_fails():
    yield [10.0], [-150.0]
    raise ChunkSourceFailed("the camera went away")


def test_stream_ik_raises_the_chunk_sources_own_exception(robot):
    answers = []
    with pytest.raises(ChunkSourceFailed, match="camera"):
        for batch in robot.stream_ik(chunks_then_the_source_fails()):
            answers.append(batch)
    assert len(answers) == 1


def test_aio_stream_ik_raises_a_bad_chunk_as_value_error(server):
    async def main():
        answers = []
        async with d2delta.aio.connect(server.target) as robot:
            with pytest.raises(ValueError) as e:
                async for batch in robot.stream_ik(chunks_then_a_matrix()):
                    answers.append(batch)
            check_the_matrix_is_named(answers, e.value)

            async def failing_source():
                yield [10.0], [-150.0]
                raise ChunkSourceFailed("the camera went away")
            answers.clear()
            with pytest.raises(ChunkSourceFailed, match="camera"):
                async for batch in robot.stream_ik(failing_source()):
                    answers.append(batch)
            assert len(answers) == 1
            # The connection is still good.
            assert await robot.health() == "SERVING"
    asyncio.run(asyncio.wait_for(main(), 120))  # a hang guard
