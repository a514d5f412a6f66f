"""Requests and answers of CalibrationService, shared by d2delta.Robot and
d2delta.aio.Robot (_ops.py). Geometry fields in mm and rad."""

import os
from typing import (Any, Dict, Iterable, List, Mapping, Optional, Sequence,
                    Tuple, Union)

import grpc

from d2delta.v1 import calibration_service_pb2 as _c
from d2delta.v1 import types_pb2 as types

from ._errors import CalibrationError
from ._ops import Unary

GEOMETRY_FIELDS = ("l1_mm", "l2_mm", "l3_mm", "l4_mm", "l5_mm", "l6_mm",
                   "theta1_offset_rad", "theta4_offset_rad")
OPTION_FIELDS = ("default_sigma_mm", "loss_scale", "outlier_threshold",
                 "holdout_folds", "holdout_seed", "max_iterations",
                 "solver_tolerance")
_LOSSES = {"none": _c.CALIBRATION_LOSS_NONE,
           "huber": _c.CALIBRATION_LOSS_HUBER,
           "cauchy": _c.CALIBRATION_LOSS_CAUCHY}
_GRPC_CODES = {code.value[0]: code for code in grpc.StatusCode}

#: A job by name or as the CalibrationJob message.
JobRef = Union[str, _c.CalibrationJob]
#: Samples: a path to a CSV, the CSV text, or rows (theta1_rad, theta4_rad,
#: x_mm, y_mm[, sigma_mm]).
Samples = Union[str, "os.PathLike[str]", Iterable[Sequence[float]]]
Prior = Union[float, Tuple[float, float]]


def job_name(job: JobRef) -> str:
    return job if isinstance(job, str) else job.name


def list_calibrations() -> Unary[List[_c.CalibrationVersion]]:
    return Unary("calibration", "ListCalibrations",
                 _c.ListCalibrationsRequest(), lambda r: list(r.versions))


def apply(lease_id: str, geometry: Optional[Mapping[str, float]],
          source: str, job: Optional[JobRef]
          ) -> Unary[_c.CalibrationVersion]:
    if (geometry is None) == (job is None):
        raise TypeError("give either geometry or job")
    if job is not None:
        request = _c.ApplyCalibrationRequest(
            lease_id=lease_id, job=job_name(job), source=source)
    else:
        assert geometry is not None
        unknown = set(geometry) - set(GEOMETRY_FIELDS)
        if unknown:
            raise TypeError(f"unknown geometry field(s): {sorted(unknown)}; "
                            f"known: {GEOMETRY_FIELDS}")
        fields = types.Geometry()
        for name, value in geometry.items():
            setattr(fields, name, value)
        request = _c.ApplyCalibrationRequest(
            lease_id=lease_id, geometry=fields, source=source)
    return Unary("calibration", "ApplyCalibration", request,
                 lambda r: r.applied)


def rollback(lease_id: str, version: int) -> Unary[_c.CalibrationVersion]:
    return Unary("calibration", "RollbackCalibration",
                 _c.RollbackCalibrationRequest(lease_id=lease_id,
                                               version=version),
                 lambda r: r.applied)


def create_job(samples: Samples, free: Optional[Iterable[str]],
               priors: Optional[Mapping[str, Prior]], loss: Optional[str],
               label: str, options: Dict[str, Any]
               ) -> Unary[_c.CalibrationJob]:
    request = _c.CreateCalibrationJobRequest(label=label)
    if isinstance(samples, os.PathLike) or (
            isinstance(samples, str) and "\n" not in samples):
        if os.fspath(samples).lower().endswith(".json"):
            # The job reads CSV text (samples_csv), never JSON as CSV.
            raise ValueError(
                f"samples = {os.fspath(samples)!r}: a server fit takes a "
                "samples CSV file (or rows); JSON samples are for d2calib fit")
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
        if loss not in _LOSSES:
            raise ValueError(f"loss = {loss!r} must be one of "
                             f"{sorted(_LOSSES)}")
        o.loss = _LOSSES[loss]
    for key, value in options.items():
        if key not in OPTION_FIELDS:
            raise TypeError(f"unknown calibration option {key!r}; known: "
                            f"{OPTION_FIELDS}")
        setattr(o, key, value)
    return Unary("calibration", "CreateCalibrationJob", request,
                 lambda r: r.job)


def get_job(job: JobRef, full: bool) -> Unary[_c.CalibrationJob]:
    view = (_c.CALIBRATION_JOB_VIEW_FULL if full
            else _c.CALIBRATION_JOB_VIEW_BASIC)
    return Unary("calibration", "GetCalibrationJob",
                 _c.GetCalibrationJobRequest(name=job_name(job), view=view),
                 lambda r: r.job)


def list_jobs() -> Unary[List[_c.CalibrationJob]]:
    return Unary("calibration", "ListCalibrationJobs",
                 _c.ListCalibrationJobsRequest(), lambda r: list(r.jobs))


def cancel_job(job: JobRef) -> Unary[_c.CalibrationJob]:
    return Unary("calibration", "CancelCalibrationJob",
                 _c.CancelCalibrationJobRequest(name=job_name(job)),
                 lambda r: r.job)


def watch_request(job: JobRef, min_interval_s: float
                  ) -> _c.WatchCalibrationJobRequest:
    request = _c.WatchCalibrationJobRequest(
        name=job_name(job), view=_c.CALIBRATION_JOB_VIEW_FULL)
    request.min_interval.FromNanoseconds(int(min_interval_s * 1e9))
    return request


def finished(job: _c.CalibrationJob) -> _c.CalibrationJob:
    """The job, or CalibrationError if it failed or was cancelled."""
    if job.state != _c.CalibrationJob.STATE_SUCCEEDED:
        raise CalibrationError(
            _GRPC_CODES.get(job.error.code, grpc.StatusCode.UNKNOWN),
            f"{job.name}: {job.error.message}")
    return job

