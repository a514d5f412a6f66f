"""Calibration calls of the Python client (mixed into Robot).

    with robot.lease("commissioning"):
        v = robot.apply_calibration({"l2_mm": 151.9, "theta1_offset_rad": 0.003},
                                    source="d2calib fit 2026-12-13")
        ...
        robot.rollback_calibration(0)        # back to the nominal geometry

Apply and rollback need the lease and are refused while the robot moves.
"""

from d2delta.v1 import calibration_service_pb2 as _c
from d2delta.v1 import calibration_service_pb2_grpc as _cg
from d2delta.v1 import types_pb2 as types

_GEOMETRY_FIELDS = ("l1_mm", "l2_mm", "l3_mm", "l4_mm", "l5_mm", "l6_mm",
                    "theta1_offset_rad", "theta4_offset_rad")


class CalibrationMixin:
    """Expects self._call, self._calibration, self._lease_id."""

    def calibrations(self):
        """Every CalibrationVersion, the nominal one (0) first."""
        return list(self._call(self._calibration.ListCalibrations,
                               _c.ListCalibrationsRequest()).versions)

    def apply_calibration(self, geometry, source=""):
        """Applies the fields of `geometry` (a dict of GEOMETRY fields, e.g.
        from d2calib's result) over the nominal geometry as a new version."""
        unknown = set(geometry) - set(_GEOMETRY_FIELDS)
        if unknown:
            raise TypeError(f"unknown geometry field(s): {sorted(unknown)}")
        request = _c.ApplyCalibrationRequest(
            lease_id=self._lease_id, geometry=types.Geometry(**geometry),
            source=source)
        return self._call(self._calibration.ApplyCalibration, request).applied

    def rollback_calibration(self, version):
        """Re-applies version `version` (0: nominal) as a new version."""
        request = _c.RollbackCalibrationRequest(lease_id=self._lease_id,
                                                version=version)
        return self._call(self._calibration.RollbackCalibration,
                          request).applied


def calibration_stub(channel):
    return _cg.CalibrationServiceStub(channel)
