"""Tracking error of an execution record, judged the way docs/motion.md
states the tracking figure: on the samples of cycles that ran on time.

The control loop samples every cycle (1 ms). When the computer stalls the
loop (a loaded machine, a virtual machine's host taking the CPU), real and
simulated drives run on at the last commanded velocity, so the measured
point moves ahead of the last setpoint; when the loop resumes it brings the
drives back within a few servo time constants (the default simulator: 6 ms).
Those samples measure the computer, not the motion. A cycle counts as late
when it started more than LATE_GAP_S after the one before it; the samples up
to SETTLE_S after it are "after a late cycle". The rest are "on time".
"""

import collections
import math
from typing import Any

LATE_GAP_S = 1.5e-3  # a wake-up 0.5 ms or more late at 1 kHz
SETTLE_S = 0.020     # > 3 servo time constants of the default simulator

TrackingReport = collections.namedtuple("TrackingReport", [
    "samples",            # samples in the record
    "late_cycles",        # cycles that started late (LATE_GAP_S)
    "on_time_samples",    # samples not within SETTLE_S after a late cycle
    "max_error_mm",       # max |measured - planned| over every sample
    "max_on_time_error_mm",  # the same over the on-time samples
    "errors_mm",          # |measured - planned| per sample
    "on_time",            # per sample: True when on time
])


def tracking(record: Any, late_gap_s: float = LATE_GAP_S,
             settle_s: float = SETTLE_S) -> "TrackingReport":
    """TrackingReport of a GetExecutionRecordResponse (robot.record()):
    |measured tool - planned tool| in mm at each sample, and which samples
    ran on time (module docstring). max_on_time_error_mm is the figure
    docs/motion.md bounds (0.2 mm on the default simulator); max_error_mm
    includes the samples after late cycles too."""
    errors: "list[float]" = []
    on_time: "list[bool]" = []
    last_late_s = -math.inf
    previous_s = None
    late = 0
    for s in record.samples:
        if previous_s is not None and s.time_s - previous_s > late_gap_s:
            last_late_s = s.time_s
            late += 1
        previous_s = s.time_s
        p, m = s.planned_tool.position, s.measured_tool.position
        errors.append(math.hypot(p.x_mm - m.x_mm, p.y_mm - m.y_mm))
        on_time.append(s.time_s - last_late_s > settle_s)
    judged = [e for e, ok in zip(errors, on_time) if ok]
    return TrackingReport(
        samples=len(errors), late_cycles=late, on_time_samples=len(judged),
        max_error_mm=max(errors, default=0.0),
        max_on_time_error_mm=max(judged, default=0.0),
        errors_mm=errors, on_time=on_time)
