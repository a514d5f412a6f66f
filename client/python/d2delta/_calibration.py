"""Calibration calls of the Python client (mixed into Robot).

    job = robot.calibrate("samples.csv", free=["l1_mm", "l2_mm", ...],
                          on_progress=lambda j: print(j.progress))
    print(job.result.report_text)         # the fit runs in the server
    with robot.lease("commissioning"):
        robot.apply_calibration(job=job.name)   # verdict must be OK

or a geometry of your own:

    with robot.lease("commissioning"):
        v = robot.apply_calibration({"l2_mm": 151.9, "theta1_offset_rad": 0.003},
                                    source="d2calib fit 2026-12-13")
        ...
        robot.rollback_calibration(0)        # back to the nominal geometry

Apply and rollback need the lease and are refused while the robot moves.
"""

import os

import grpc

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

    def apply_calibration(self, geometry=None, source="", job=None):
        """Applies the fields of `geometry` (a dict of GEOMETRY fields, e.g.
        from d2calib's result) over the nominal geometry as a new version,
        or, with `job` (a name or CalibrationJob), that job's result."""
        if (geometry is None) == (job is None):
            raise TypeError("give either geometry or job")
        if job is not None:
            request = _c.ApplyCalibrationRequest(
                lease_id=self._lease_id, job=_job_name(job), source=source)
        else:
            unknown = set(geometry) - set(_GEOMETRY_FIELDS)
            if unknown:
                raise TypeError(
                    f"unknown geometry field(s): {sorted(unknown)}")
            request = _c.ApplyCalibrationRequest(
                lease_id=self._lease_id, geometry=types.Geometry(**geometry),
                source=source)
        return self._call(self._calibration.ApplyCalibration, request).applied

    # --- jobs ----------------------------------------------------------------
    def start_calibration(self, samples, free=None, priors=None, loss=None,
                          label="", **options):
        """Queues a fit in the server; returns the CalibrationJob at once.

        samples: a path to a samples CSV, the CSV text (str with newlines),
          or rows of (theta1_rad, theta4_rad, x_mm, y_mm[, sigma_mm]).
        free: parameter names to fit (None: the server's default set).
        priors: {name: sigma} or {name: (sigma, value)}.
        loss: None, "none", "huber" or "cauchy".
        options: default_sigma_mm, loss_scale, outlier_threshold,
          holdout_folds, holdout_seed, max_iterations, solver_tolerance
          (CalibrationOptions).
        """
        request = _c.CreateCalibrationJobRequest(label=label)
        if isinstance(samples, os.PathLike) or (
                isinstance(samples, str) and "\n" not in samples):
            with open(samples, encoding="utf-8") as f:
                request.samples_csv = f.read()
        elif isinstance(samples, str):
            request.samples_csv = samples
        else:
            for row in samples:
                request.samples.add(
                    theta1_rad=row[0], theta4_rad=row[1], x_mm=row[2],
                    y_mm=row[3], sigma_mm=row[4] if len(row) > 4 else 0.0)
        o = request.options
        o.free_parameters.extend(free or [])
        for name, prior in (priors or {}).items():
            if isinstance(prior, tuple):
                o.priors.add(parameter=name, sigma=prior[0], value=prior[1])
            else:
                o.priors.add(parameter=name, sigma=prior)
        if loss is not None:
            o.loss = _LOSSES[loss]
        for key, value in options.items():
            if key not in _OPTION_FIELDS:
                raise TypeError(f"unknown calibration option {key!r}")
            setattr(o, key, value)
        return self._call(self._calibration.CreateCalibrationJob,
                          request).job

    def calibration_job(self, job, full=True):
        """The CalibrationJob now (with the report text and JSON if full)."""
        view = (_c.CALIBRATION_JOB_VIEW_FULL if full
                else _c.CALIBRATION_JOB_VIEW_BASIC)
        return self._call(self._calibration.GetCalibrationJob,
                          _c.GetCalibrationJobRequest(name=_job_name(job),
                                                      view=view)).job

    def calibration_jobs(self):
        """Every job the server keeps, newest first."""
        return list(self._call(self._calibration.ListCalibrationJobs,
                               _c.ListCalibrationJobsRequest()).jobs)

    def cancel_calibration(self, job):
        """Cancels a queued or running job; returns it."""
        return self._call(self._calibration.CancelCalibrationJob,
                          _c.CancelCalibrationJobRequest(
                              name=_job_name(job))).job

    def watch_calibration(self, job, min_interval_s=0.05):
        """Yields the job at each change until it ends (the last one with
        the full report)."""
        from ._client import D2DeltaError  # noqa: circular at import time
        request = _c.WatchCalibrationJobRequest(
            name=_job_name(job), view=_c.CALIBRATION_JOB_VIEW_FULL)
        request.min_interval.FromNanoseconds(int(min_interval_s * 1e9))
        try:
            for message in self._calibration.WatchCalibrationJob(request):
                yield message.job
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None

    def calibrate(self, samples, on_progress=None, **kwargs):
        """start_calibration + watch to the end: the final CalibrationJob.
        Raises D2DeltaError if the job failed or was cancelled; a job that
        ran returns whatever its verdict (check job.result.verdict)."""
        from ._client import D2DeltaError  # noqa: circular at import time
        job = self.start_calibration(samples, **kwargs)
        for job in self.watch_calibration(job):
            if on_progress is not None:
                on_progress(job)
        if job.state != _c.CalibrationJob.STATE_SUCCEEDED:
            raise D2DeltaError(
                _GRPC_CODES.get(job.error.code, grpc.StatusCode.UNKNOWN),
                f"{job.name}: {job.error.message}")
        return job

    def rollback_calibration(self, version):
        """Re-applies version `version` (0: nominal) as a new version."""
        request = _c.RollbackCalibrationRequest(lease_id=self._lease_id,
                                                version=version)
        return self._call(self._calibration.RollbackCalibration,
                          request).applied


_LOSSES = {"none": _c.CALIBRATION_LOSS_NONE,
           "huber": _c.CALIBRATION_LOSS_HUBER,
           "cauchy": _c.CALIBRATION_LOSS_CAUCHY}
_OPTION_FIELDS = ("default_sigma_mm", "loss_scale", "outlier_threshold",
                  "holdout_folds", "holdout_seed", "max_iterations",
                  "solver_tolerance")
_GRPC_CODES = {code.value[0]: code for code in grpc.StatusCode}


def _job_name(job):
    return job if isinstance(job, str) else job.name


def calibration_stub(channel):
    return _cg.CalibrationServiceStub(channel)
