#!/usr/bin/python3
"""The paper's experiment (section 4, as fixed by paper-notes), end to end.

Moves the tool to (20, -155), runs the circle of radius 20 mm about
(0, -155) twice at 100 mm/s with jerk-limited ramps, fetches the execution
record and writes:
  OUT/paper_circle.csv   planned vs measured (RECORD_CSV_COLUMNS)
  OUT/paper_circle.svg   X and Y position, velocity and acceleration against
                         time, planned vs measured: the paper's Figures 7-12
It prints the tracking error and exits 1 if a pass criterion fails:
  - FK of the commanded joints equals the plan within 1e-6 mm;
  - the measured tool point (FK of the measured joints) is within 0.2 mm of
    the plan at the same time (the default simulator: a 30 Hz, zeta 0.9
    position loop with velocity feed-forward and 2^17-count encoders lags
    the plan by roughly a / wn^2 plus one quantisation step), on every
    sample of a cycle that ran on time: the 20 ms after a late cycle (the
    computer, not the motion: d2delta.tracking) are shown apart, judged
    only against the drives' run-on (2 mm);
  - at least a quarter of the samples ran on time (else the machine was
    too busy to judge the motion at all).

    paper_circle.py [--target HOST:PORT | --start-server] [--out DIR]

With --start-server it starts build/bin/d2deltad on the simulated backend on
a free port and stops it at the end.
"""

import argparse
import math
import os
import pathlib
import subprocess
import sys
import tempfile
from typing import Sequence, Tuple

ROOT = pathlib.Path(__file__).resolve().parents[3]
BUILD = pathlib.Path(os.environ.get("D2DELTA_BUILD_DIR", ROOT / "build"))
try:
    import d2delta  # installed (the wheel)
except ImportError:
    sys.path.insert(0, str(BUILD / "python"))  # or staged by the build
    import d2delta  # noqa: E402
from d2delta.v1.motion_service_pb2 import (  # noqa: E402
    GetExecutionRecordResponse)

CENTER = (0.0, -155.0)
RADIUS_MM = 20.0
SPEED_MM_PER_S = 100.0
TURNS = 2.0
COMMANDED_TOLERANCE_MM = 1e-6
TRACKING_TOLERANCE_MM = 0.2
# After a late cycle the drives run on at the commanded speed: at most
# 2 zeta / wn = 9.5 ms of travel ahead of the setpoint (about 1 mm at
# 100 mm/s), whatever the stall.
LATE_TRACKING_TOLERANCE_MM = 2.0
MIN_ON_TIME_FRACTION = 0.25


def start_server() -> Tuple["subprocess.Popen[str]", str]:
    state = tempfile.mkdtemp(prefix="d2delta-circle-")
    proc = subprocess.Popen(
        [str(BUILD / "bin" / "d2deltad"), "--listen", "127.0.0.1:0",
         "--state-dir", state, "--log-level", "warning"],
        stdout=subprocess.PIPE, text=True)
    assert proc.stdout is not None
    line = proc.stdout.readline()
    if "listening on" not in line:
        proc.kill()
        sys.exit("d2deltad did not start")
    return proc, line.split()[-1]


def fk_error_of_commanded(robot: d2delta.Robot,
                          record: GetExecutionRecordResponse) -> float:
    """Largest |FK(commanded joints) - planned tool| over the record (mm)."""
    worst = 0.0
    for s in record.samples:
        pose = robot.fk(s.commanded.theta1_rad, s.commanded.theta4_rad)
        p = s.planned_tool.position
        worst = max(worst, math.hypot(pose.tool.x_mm - p.x_mm,
                                      pose.tool.y_mm - p.y_mm))
    return worst


def plot(rows: Sequence[Sequence[float]], path: pathlib.Path) -> bool:
    try:
        import matplotlib  # type: ignore[import]
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # type: ignore[import]
    except ImportError:
        print("matplotlib missing (apt install python3-matplotlib): no plot")
        return False
    cols = d2delta.RECORD_CSV_COLUMNS
    data = {c: [r[i] for r in rows] for i, c in enumerate(cols)}
    t = data["time_s"]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    panels = [("x_mm", "X position (mm)"), ("y_mm", "Y position (mm)"),
              ("vx_mm_per_s", "X velocity (mm/s)"),
              ("vy_mm_per_s", "Y velocity (mm/s)"),
              ("ax_mm_per_s2", "X acceleration (mm/s²)"),
              ("ay_mm_per_s2", "Y acceleration (mm/s²)")]
    for ax, (key, label) in zip(axes.flat, panels):
        ax.plot(t, data["planned_" + key], label="planned", lw=2.0)
        ax.plot(t, data["measured_" + key], "--", label="measured (FK, J)",
                lw=1.2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0][0].legend(loc="upper right")
    fig.suptitle("D2 circle r = 20 mm about (0, -155), 2 turns at 100 mm/s: "
                 "planned vs measured (simulated robot)")
    fig.tight_layout()
    fig.savefig(path)
    return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--target", default="127.0.0.1:50051")
    ap.add_argument("--start-server", action="store_true")
    ap.add_argument("--out", default=".")
    args = ap.parse_args()
    proc = None
    if args.start_server:
        proc, args.target = start_server()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    try:
        with d2delta.connect(args.target) as robot, robot.lease("paper-circle"):
            robot.enable()
            start = (CENTER[0] + RADIUS_MM, CENTER[1])
            robot.move_line(*start)
            done = robot.move_circle(CENTER, radius_mm=RADIUS_MM,
                                     start_angle_rad=0.0, turns=TURNS,
                                     tool_speed_mm_per_s=SPEED_MM_PER_S)
            record = robot.record(done.motion_id)
            rows = robot.record_csv(done.motion_id, out / "paper_circle.csv")
            commanded_err = fk_error_of_commanded(robot, record)
    finally:
        if proc is not None:
            proc.terminate()
            proc.wait(timeout=5)
    t = d2delta.tracking(record)
    duration = done.planned_duration.ToNanoseconds() * 1e-9
    print(f"motion {done.motion_id}: {len(rows)} samples, "
          f"planned duration {duration:.4f} s")
    print(f"max |FK(commanded) - plan| = {commanded_err:.3g} mm "
          f"(limit {COMMANDED_TOLERANCE_MM:g})")
    print(f"max tracking error |measured - plan| = {t.max_error_mm:.4f} mm "
          f"over all {t.samples} samples")
    print(f"  on time: {t.max_on_time_error_mm:.4f} mm over "
          f"{t.on_time_samples} samples (limit {TRACKING_TOLERANCE_MM:g})")
    late_worst = max((e for e, ok in zip(t.errors_mm, t.on_time) if not ok),
                     default=0.0)
    print(f"  after {t.late_cycles} late cycles: {late_worst:.4f} mm over "
          f"{t.samples - t.on_time_samples} samples "
          f"(limit {LATE_TRACKING_TOLERANCE_MM:g})")
    if plot(rows, out / "paper_circle.svg"):
        print(f"wrote {out / 'paper_circle.csv'} and {out / 'paper_circle.svg'}")
    ok = (commanded_err <= COMMANDED_TOLERANCE_MM and
          t.max_on_time_error_mm <= TRACKING_TOLERANCE_MM and
          late_worst <= LATE_TRACKING_TOLERANCE_MM and
          t.on_time_samples >= MIN_ON_TIME_FRACTION * t.samples)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
