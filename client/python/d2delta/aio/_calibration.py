"""Calibration calls of the asyncio client: d2delta._calibration's,
awaited; watch_calibration is an async iterator (requests from
d2delta._calibration_ops; docstrings from the sync client)."""

from typing import (Any, AsyncIterator, Callable, Iterable, List, Mapping,
                    Optional)

from d2delta.v1 import calibration_service_pb2 as _c

from .. import _calibration_ops as ops
from .._calibration import CalibrationMixin as SyncCalibration
from .._calibration_ops import JobRef, Prior, Samples
from ._base import AsyncBase, docs_from


@docs_from(SyncCalibration)
class CalibrationMixin(AsyncBase):
    async def calibrations(self) -> List[_c.CalibrationVersion]:
        return await self._run(ops.list_calibrations())

    async def apply_calibration(
            self, geometry: Optional[Mapping[str, float]] = None,
            source: str = "", job: Optional[JobRef] = None
    ) -> _c.CalibrationVersion:
        return await self._run(ops.apply(self._lease_for_call(), geometry,
                                         source, job))

    async def rollback_calibration(self, version: int
                                   ) -> _c.CalibrationVersion:
        return await self._run(ops.rollback(self._lease_for_call(), version))

    async def start_calibration(self, samples: Samples,
                                free: Optional[Iterable[str]] = None,
                                priors: Optional[Mapping[str, Prior]] = None,
                                loss: Optional[str] = None, label: str = "",
                                **options: Any) -> _c.CalibrationJob:
        return await self._run(ops.create_job(samples, free, priors, loss,
                                              label, options))

    async def calibration_job(self, job: JobRef, full: bool = True
                              ) -> _c.CalibrationJob:
        return await self._run(ops.get_job(job, full))

    async def calibration_jobs(self) -> List[_c.CalibrationJob]:
        return await self._run(ops.list_jobs())

    async def cancel_calibration(self, job: JobRef) -> _c.CalibrationJob:
        return await self._run(ops.cancel_job(job))

    async def watch_calibration(self, job: JobRef,
                                min_interval_s: float = 0.05, *,
                                timeout_s: Optional[float] = None
                                ) -> AsyncIterator[_c.CalibrationJob]:
        async for message in self._stream(
                self._stubs.calibration.WatchCalibrationJob,
                ops.watch_request(job, min_interval_s), timeout_s):
            yield message.job

    async def calibrate(self, samples: Samples,
                        on_progress: Optional[
                            Callable[[_c.CalibrationJob], None]] = None,
                        **kwargs: Any) -> _c.CalibrationJob:
        job = await self.start_calibration(samples, **kwargs)
        async for job in self.watch_calibration(job):
            if on_progress is not None:
                on_progress(job)
        return ops.finished(job)
