"""The exception hierarchy of the Python SDK (d2delta._errors): every
d2delta.v1.ErrorReason maps to its own class under D2DeltaError, and the
real server's errors arrive as those classes with their facts (field,
value, limit from the ErrorInfo metadata; the final MotionStatus of a
failed motion). Truth: the enum in the protos, the server's documented
contract (docs/api.md "Errors") and the limits of a configuration written
here (GetRobotInfo does not report the motion limits)."""

import math
import os
import subprocess
import sys

import grpc
import pytest

from conftest import BUILD, ROOT, ServerProcess, skip_or_fail

import d2delta
from d2delta.v1 import error_reason_pb2
from d2delta.v1 import motion_service_pb2 as m

PREFIX = "ERROR_REASON_"


def test_every_reason_of_the_enum_maps_to_a_subclass():
    names = [v.name[len(PREFIX):]
             for v in error_reason_pb2.ErrorReason.DESCRIPTOR.values]
    assert len(names) > 40
    for name in names:
        reason = d2delta.ErrorReason(name)
        cls = d2delta.error_class(reason, grpc.StatusCode.UNKNOWN)
        if name == "UNSPECIFIED":
            assert cls is d2delta.D2DeltaError
            continue
        assert issubclass(cls, d2delta.D2DeltaError), name
        assert cls is not d2delta.D2DeltaError, name
        err = cls(grpc.StatusCode.FAILED_PRECONDITION, "msg", name, "f",
                  {"holder": "h"})
        assert err.reason is reason and err.field == "f"
        assert err.metadata == {"holder": "h"} and err.message == "msg"


def test_the_written_out_enum_is_exactly_the_protos():
    names = [v.name[len(PREFIX):]
             for v in error_reason_pb2.ErrorReason.DESCRIPTOR.values]
    assert [r.name for r in d2delta.ErrorReason] == names
    assert all(r.value == r.name for r in d2delta.ErrorReason)


def test_a_misspelt_reason_is_a_type_error(tmp_path):
    # ErrorReason is a real class to mypy (not Any): a typo is caught.
    if subprocess.run([sys.executable, "-m", "mypy", "--version"],
                      capture_output=True).returncode != 0:
        skip_or_fail("mypy is missing (scripts/install-deps.sh)")
    sample = tmp_path / "typo.py"
    sample.write_text("import d2delta\n"
                      "ok = d2delta.ErrorReason.LEASE_TAKEN\n"
                      "typo = d2delta.ErrorReason.LEASE_TAKEM\n")
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file",
         str(ROOT / "client" / "python" / "mypy.ini"), "--no-incremental",
         "--cache-dir", str(tmp_path / "cache"), str(sample)],
        capture_output=True, text=True,
        env={**os.environ, "MYPYPATH": str(BUILD / "python")})
    assert "typo.py:3:" in out.stdout and "LEASE_TAKEM" in out.stdout, \
        out.stdout + out.stderr
    assert "typo.py:2:" not in out.stdout, out.stdout


@pytest.mark.parametrize("name, cls", [
    ("LEASE_HELD", d2delta.LeaseError),
    ("LEASE_REQUIRED", d2delta.LeaseError),
    ("LEASE_EXPIRED", d2delta.LeaseLostError),
    ("LEASE_TAKEN", d2delta.LeaseLostError),
    ("NOT_ENABLED", d2delta.NotEnabledError),
    ("CONTROLLER_FAULT", d2delta.FaultError),
    ("BEYOND_REACH", d2delta.BeyondReachError),
    ("JOINT_LIMIT", d2delta.OutOfRangeError),
    ("SHUTTING_DOWN", d2delta.ConnectionLostError),
])
def test_named_reasons_map_as_documented(name, cls):
    got = d2delta.error_class(d2delta.ErrorReason(name),
                              grpc.StatusCode.UNKNOWN)
    assert got is cls
    assert issubclass(d2delta.BeyondReachError, d2delta.OutOfRangeError)
    assert issubclass(d2delta.LeaseLostError, d2delta.LeaseError)


def test_statuses_without_a_reason_map_by_code():
    none = d2delta.ErrorReason.UNSPECIFIED
    assert d2delta.error_class(none, grpc.StatusCode.UNAVAILABLE) is \
        d2delta.ConnectionLostError
    assert d2delta.error_class(none, grpc.StatusCode.DEADLINE_EXCEEDED) is \
        d2delta.DeadlineError
    assert d2delta.error_class(none, grpc.StatusCode.ABORTED) is \
        d2delta.D2DeltaError


def test_a_dead_server_is_connection_lost():
    # Port 1 on loopback: nothing listens there.
    with d2delta.connect("127.0.0.1:1", timeout=5) as robot:
        with pytest.raises(d2delta.ConnectionLostError) as e:
            robot.info()
    assert e.value.code == grpc.StatusCode.UNAVAILABLE


def test_beyond_reach_is_an_out_of_range_error(robot):
    with pytest.raises(d2delta.BeyondReachError) as e:
        robot.ik(0, -300)
    assert e.value.code == grpc.StatusCode.OUT_OF_RANGE
    # The request field, and the facts as numbers: the distance from the
    # left pivot A to the elbow joint E, and the reach L1 + L2. Truth from
    # the default geometry: A = (-L5/2, 0), E = o - (L6/2, 0).
    info = robot.info().geometry
    ax, ex, ey = -info.l5_mm / 2, 0 - info.l6_mm / 2, -300.0
    assert e.value.field == "tool"
    assert e.value.value == pytest.approx(math.hypot(ex - ax, ey), abs=1e-3)
    assert e.value.limit == pytest.approx(info.l1_mm + info.l2_mm, abs=1e-3)
    assert "y_mm = -300" in e.value.message
    assert isinstance(e.value, d2delta.OutOfRangeError)
    assert isinstance(e.value, d2delta.D2DeltaError)


# A tool speed limit no default has, so that err.limit can only be it.
CONFIGURED_TOOL_SPEED_MM_PER_S = 123.5


def test_a_limit_above_the_configured_one_carries_value_and_limit(tmp_path):
    config = tmp_path / "d2deltad.yaml"
    config.write_text("motion:\n  limits:\n    tool_speed_mm_per_s: "
                      f"{CONFIGURED_TOOL_SPEED_MM_PER_S}\n")
    s = ServerProcess("--config", str(config))
    try:
        with d2delta.connect(s.target) as robot, \
                robot.lease("pytest-errors"):
            robot.enable()
            with pytest.raises(d2delta.OutOfRangeError) as e:
                robot.move_line(0, -150, tool_speed_mm_per_s=1e6)
    finally:
        s.stop()
    err = e.value
    assert err.reason is d2delta.ErrorReason.LIMIT_EXCEEDED
    assert err.field.endswith("tool_speed_mm_per_s")
    assert err.value == pytest.approx(1e6)
    assert err.limit == pytest.approx(CONFIGURED_TOOL_SPEED_MM_PER_S)


def test_not_enabled_and_lease_held_are_their_classes(robot, server):
    with robot.lease("pytest-errors-2"):
        robot.disable()
        with pytest.raises(d2delta.NotEnabledError):
            robot.move_line(0, -150)
        with d2delta.connect(server.target) as other:
            with pytest.raises(d2delta.LeaseError) as e:
                other.lease("someone else")
            assert e.value.metadata.get("holder") == "pytest-errors-2"
            assert not isinstance(e.value, d2delta.LeaseLostError)


def test_a_motion_that_fails_raises_motion_failed_with_its_status(robot):
    with robot.lease("pytest-errors-3"):
        robot.enable()
        robot.move_line(0, -150)
        started = robot.move_line(0, -170, tool_speed_mm_per_s=10,
                                  wait=False)
        robot.stop()
        with pytest.raises(d2delta.MotionFailedError) as e:
            robot.wait(started.motion_id)
    err = e.value
    assert err.status.motion_id == started.motion_id == err.motion_id
    assert err.outcome == err.status.outcome != m.MOTION_OUTCOME_SUCCEEDED
    assert err.code == grpc.StatusCode.ABORTED
    assert m.MotionOutcome.Name(err.outcome) in err.message
    assert isinstance(err, d2delta.D2DeltaError)


def test_not_finite_is_a_request_error(robot):
    with pytest.raises(d2delta.RequestError) as e:
        robot.fk(math.nan, 0.0)
    assert e.value.reason is d2delta.ErrorReason.NOT_FINITE


def test_margins_that_leave_no_workspace_are_out_of_range(robot):
    # 1.2 rad from both singularity types excludes every pose of the
    # default robot: the margins are out of range, nothing is "not found".
    with pytest.raises(d2delta.OutOfRangeError) as e:
        robot.workspace_boundary(margins=(1.2, 1.2))
    assert e.value.code == grpc.StatusCode.OUT_OF_RANGE
    assert e.value.reason is d2delta.ErrorReason.SINGULARITY
    assert e.value.field == "margins"
