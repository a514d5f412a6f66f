"""Applying and rolling back calibrations through the Python client; truth:
the server's FK before/after compared with the nominal and with a changed
link length's effect direction, and the version bookkeeping."""

import grpc
import pytest


def test_apply_and_rollback_change_fk(robot):
    import d2delta
    before = robot.fk(0.2, -0.1).tool
    nominal_l2 = robot.info().geometry.l2_mm
    with robot.lease("pytest-cal"):
        v = robot.apply_calibration({"l2_mm": nominal_l2 + 1.0},
                                    source="pytest")
        assert v.current and v.version >= 1
        after = robot.fk(0.2, -0.1).tool
        # A longer left distal link moves the tool: FK must change.
        assert abs(after.y_mm - before.y_mm) > 0.1
        assert robot.info().geometry.l2_mm == pytest.approx(nominal_l2 + 1.0)
        back = robot.rollback_calibration(0)
        assert back.version == v.version + 1
        again = robot.fk(0.2, -0.1).tool
        assert again.x_mm == pytest.approx(before.x_mm, abs=1e-9)
        assert again.y_mm == pytest.approx(before.y_mm, abs=1e-9)
        versions = robot.calibrations()
        assert versions[0].version == 0 and versions[-1].current
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot.apply_calibration({"l2_mm": -1.0})
        assert e.value.code == grpc.StatusCode.INVALID_ARGUMENT
    with pytest.raises(d2delta.D2DeltaError) as e:
        robot.apply_calibration({"l2_mm": nominal_l2})
    assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION


def test_a_geometry_whose_limits_exclude_the_robot_is_refused(robot):
    """Found by the fuzzer: applying limits that leave the robot outside
    them would make its very next setpoint (the hold) out of limits."""
    import d2delta
    from d2delta.v1 import calibration_service_pb2 as c
    from d2delta.v1 import types_pb2 as types
    theta1 = robot.state().measured_joints.theta1_rad
    with robot.lease("pytest-cal-limits"):
        before = robot.info().geometry
        request = c.ApplyCalibrationRequest(
            lease_id=robot._lease_id, source="limits below the robot",
            geometry=types.Geometry(limits=types.JointLimits(
                theta1_min_rad=-1.5, theta1_max_rad=theta1 - 0.1)))
        with pytest.raises(d2delta.D2DeltaError) as e:
            robot._call(robot._calibration.ApplyCalibration, request)
        assert e.value.code == grpc.StatusCode.FAILED_PRECONDITION
        assert "theta1" in e.value.message
        assert "outside the new geometry's limits" in e.value.message
        # Nothing changed.
        assert robot.info().geometry == before
