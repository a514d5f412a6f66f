"""Calibration calls of the sync client (mixed into Robot).

    job = robot.calibrate("samples.csv", free=["l1_mm", "l2_mm", ...],
                          on_progress=lambda j: print(j.progress))
    print(job.result.report_text)         # the fit runs in the server
    with robot.lease("commissioning"):
        robot.apply_calibration(job=job.name)   # verdict must be OK

Apply and rollback need the lease and are refused while the robot moves.
Geometry fields in mm and rad (_calibration_ops.GEOMETRY_FIELDS).
"""

from typing import Any, Callable, Iterable, Iterator, List, Mapping, Optional

from d2delta.v1 import calibration_service_pb2 as _c

from . import _calibration_ops as ops
from ._base import SyncBase
from ._calibration_ops import JobRef, Prior, Samples


class CalibrationMixin(SyncBase):
    def calibrations(self) -> List[_c.CalibrationVersion]:
        """Every CalibrationVersion, the nominal one (0) first."""
        return self._run(ops.list_calibrations())

    def apply_calibration(self, geometry: Optional[Mapping[str, float]] = None,
                          source: str = "", job: Optional[JobRef] = None
                          ) -> _c.CalibrationVersion:
        """Applies `geometry` (GEOMETRY_FIELDS, mm and rad) over the nominal
        geometry as a new version, or, with `job`, that job's result."""
        return self._run(ops.apply(self._lease_for_call(), geometry, source,
                                   job))

    def rollback_calibration(self, version: int) -> _c.CalibrationVersion:
        """Re-applies version `version` (0: nominal) as a new version."""
        return self._run(ops.rollback(self._lease_for_call(), version))

    # --- jobs ----------------------------------------------------------------
    def start_calibration(self, samples: Samples,
                          free: Optional[Iterable[str]] = None,
                          priors: Optional[Mapping[str, Prior]] = None,
                          loss: Optional[str] = None, label: str = "",
                          **options: Any) -> _c.CalibrationJob:
        """Queues a fit in the server; returns the CalibrationJob at once.
        samples: a CSV path (not JSON: ValueError), the CSV text, or rows
        (theta1_rad, theta4_rad, x_mm, y_mm[, sigma_mm]); free: parameters
        to fit; priors: {name: sigma} or {name: (sigma, value)}; loss:
        "none", "huber", "cauchy"; options: CalibrationOptions fields
        (OPTION_FIELDS)."""
        return self._run(ops.create_job(samples, free, priors, loss, label,
                                        options))

    def calibration_job(self, job: JobRef, full: bool = True
                        ) -> _c.CalibrationJob:
        """The CalibrationJob now (with the report text and JSON if full)."""
        return self._run(ops.get_job(job, full))

    def calibration_jobs(self) -> List[_c.CalibrationJob]:
        """Every job the server keeps, newest first."""
        return self._run(ops.list_jobs())

    def cancel_calibration(self, job: JobRef) -> _c.CalibrationJob:
        """Cancels a queued or running job; returns it."""
        return self._run(ops.cancel_job(job))

    def watch_calibration(self, job: JobRef, min_interval_s: float = 0.05, *,
                          timeout_s: Optional[float] = None
                          ) -> Iterator[_c.CalibrationJob]:
        """Yields the job at each change (at most every min_interval_s, s)
        until it ends, the last one with the full report. No total timeout
        unless timeout_s."""
        for message in self._stream(self._stubs.calibration.WatchCalibrationJob,
                                    ops.watch_request(job, min_interval_s),
                                    timeout_s):
            yield message.job

    def calibrate(self, samples: Samples,
                  on_progress: Optional[Callable[[_c.CalibrationJob], None]]
                  = None, **kwargs: Any) -> _c.CalibrationJob:
        """start_calibration + watch to the end: the final CalibrationJob.
        Raises CalibrationError if the job failed or was cancelled; a job
        that ran returns whatever its verdict (job.result.verdict)."""
        job = self.start_calibration(samples, **kwargs)
        for job in self.watch_calibration(job):
            if on_progress is not None:
                on_progress(job)
        return ops.finished(job)
