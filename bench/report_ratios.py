#!/usr/bin/env python3
"""Prints benchmark ratios against baselines measured in the same run.

Reads Google Benchmark JSON (with repetitions, median aggregates) and checks
the targets of docs/dev/performance.md. With --check, exits 1 if one is missed.

The calibration fit (docs/dev/performance.md, "Calibration fit"): its times and
ratios come from bench_calibration's JSON like the others (the scipy
baseline runs inside that benchmark); the solution check needs
--calibration-fit=FILE (bench_calibration --fit_out: every fit's parameters
and the differences of their predictions).
"""
import json
import sys

# (name, numerator, denominator, target, direction): ratio = time(num) /
# time(den); "max" means ratio <= target, "min" means ratio >= target;
# target None: reported without a target.
TARGETS = [
    ("unary IK RPC / empty RPC (same server, channel)", "BM_IkRpc",
     "BM_EmptyRpc", 1.1, "max"),
    # Throughput ratios: points/s over loopback / points/s in process.
    ("stream IK RPC / in-process batch IK (throughput)",
     "BM_InProcessBatchIk", "BM_StreamIkRpc", 0.2, "min"),
    ("unary batch IK RPC / in-process batch IK (throughput)",
     "BM_InProcessBatchIk", "BM_BatchIkRpc", 0.2, "min"),
    # Issue 16: 24 preempting movers and 8 enablers in flight (each waiting
    # for the loop) against an idle server; reported, not gated.
    ("FK RPC under waiting hand-overs / idle", "BM_FkRpcUnderHandOvers",
     "BM_FkRpcIdle", None, None),
    ("Stop RPC under waiting hand-overs / idle", "BM_StopRpcUnderHandOvers",
     "BM_StopRpcIdle", None, None),
    ("checked IK / bare closed-form IK", "BM_InverseKinematics",
     "BM_BareClosedFormIk", 1.5, "max"),
    ("Newton-Raphson IK / checked IK", "BM_NewtonIk", "BM_InverseKinematics",
     3.0, "min"),
    ("scalar IK loop / batch IK (per point)", "BM_ScalarIkLoop", "BM_BatchIk",
     1.5, "min"),
    # Planning time in units of one checked IK call (bench_planning).
    ("paper circle plan / checked IK call", "BM_PlanCircle", "BM_IkBaseline",
     None, None),
    ("1,000-waypoint plan, per waypoint / checked IK call",
     "BM_PlanWaypoints1000", "BM_IkBaseline", None, None),
    # Per-cycle costs on the control loop (bench_planning, issue 7), in
    # units of one cycle's plan sample (state + checked IK).
    ("override governor at its target / cycle sample",
     "BM_OverrideStepSteady", "BM_CycleSample", 2.0, "max"),
    ("override governor while changing / cycle sample",
     "BM_OverrideStepChanging", "BM_CycleSample", None, None),
    ("Cartesian jog cycle at speed / cycle sample", "BM_JogStep",
     "BM_CycleSample", None, None),
    # Modbus bus cycle, both drives (bench_modbus_bus): the I/O of one cycle
    # in raw Modbus TCP round trips on the same loopback. A steady-state
    # cycle makes 10.3 requests (per drive 3 reads and 2 writes, plus the
    # controlword every 10th and the error code every 20th cycle); the
    # target allows twice that (a noisy 2-core VM).
    ("Modbus cycle at 1000 Hz (max) / raw Modbus round trip",
     "BM_ModbusBusCycle/hz:1000", "BM_ModbusRoundTrip", 20.0, "max"),
    ("Modbus cycle at 250 Hz / raw Modbus round trip",
     "BM_ModbusBusCycle/hz:250", "BM_ModbusRoundTrip", None, None),
    ("Modbus cycle at 200 Hz / raw Modbus round trip",
     "BM_ModbusBusCycle/hz:200", "BM_ModbusRoundTrip", None, None),
]
# Counters printed beside the time per item (besides every *_fraction).
SHOWN_COUNTERS = ["period_mean_ms", "period_sd_us", "jitter_p99_us",
                  "period_max_ms", "tx_per_cycle"]

# Calibration fit (bench_calibration, scipy baseline inside it). Ceres as
# users call it: the solve of Calibrate() at the tolerance 1e-14
# (CalibrationOptions::solver_tolerance, scipy's xtol = ftol = gtol); for
# reference the same at the library's default 1e-12 and the whole
# Calibrate() call. Ratio = scipy time / Ceres time. The gated
# baseline is least_squares with its defaults (method 'trf', jac '2-point')
# on the residual vectorised with numpy, as the issue states it; the others
# (lm, the analytic Jacobian) are reported beside it.
CERES_SOLVE = "BM_CalibrationSolve"
CERES_DEFAULT_TOL = "BM_CalibrationSolveDefaultTol"
CERES_CALL = "BM_CalibrateCall"
GATED_SCIPY_FIT = "trf/2-point"
SCIPY_FITS = ["trf/2-point", "lm/2-point", "trf/analytic", "lm/analytic"]
CALIBRATION_TARGETS = [
    (f"scipy {GATED_SCIPY_FIT} / Calibrate() solve",
     f"BM_Scipy/{GATED_SCIPY_FIT}", CERES_SOLVE, 3.0, "min"),
] + [
    (f"scipy {f} / Calibrate() solve", f"BM_Scipy/{f}", CERES_SOLVE, None,
     None) for f in SCIPY_FITS if f != GATED_SCIPY_FIT
] + [
    (f"scipy {f} / Calibrate() solve at tol 1e-12", f"BM_Scipy/{f}",
     CERES_DEFAULT_TOL, None, None) for f in SCIPY_FITS
] + [
    ("whole Calibrate() call / its solve", CERES_CALL, CERES_SOLVE, None,
     None),
]
TARGETS += CALIBRATION_TARGETS
CALIBRATION_BENCHMARKS = {CERES_SOLVE, CERES_DEFAULT_TOL, CERES_CALL} | {
    f"BM_Scipy/{f}" for f in SCIPY_FITS}
SOLUTION_TARGET_MM = 1e-6  # fitted lengths and predictions, at most
LENGTHS = ["l1_mm", "l2_mm", "l3_mm", "l4_mm", "l5_mm", "l6_mm",
           "frame_x_mm", "frame_y_mm"]
OFFSETS = ["theta1_offset_rad", "theta4_offset_rad"]
# Lever arms that turn an angle difference into mm: an offset moves the
# active arm's tip (nominal L1 = L4) by offset * L; the device rotation moves
# the farthest measured point by rotation * its distance.
ARM_MM = 57.927


def load(paths):
    benchmarks = []
    for path in paths:
        with open(path) as f:
            benchmarks += json.load(f)["benchmarks"]
    return benchmarks


def main(argv):
    paths = [a for a in argv[1:] if not a.startswith("--")]
    check = "--check" in argv[1:]
    ns_per_item = {}
    counters = {}
    for b in load(paths):
        if b.get("aggregate_name", "median") != "median":
            continue
        if b.get("error_occurred"):
            continue
        name = b["run_name"] if "run_name" in b else b["name"]
        name = name.replace("/real_time", "").replace("/manual_time", "")
        ns_per_item[name] = 1e9 / b["items_per_second"]
        counters[name] = {k: v for k, v in b.items()
                          if k.endswith("_fraction") or k in SHOWN_COUNTERS}
    if any(name not in CALIBRATION_BENCHMARKS for name in ns_per_item):
        print("per item: point, call, plan, waypoint, Modbus request or bus "
              "cycle (median of 3):")
    for name, ns in ns_per_item.items():
        if name in CALIBRATION_BENCHMARKS:
            continue
        extra = "".join(f"  {k}={v:g}" for k, v in counters[name].items())
        rate = 1e3 / ns
        print(f"  {name:32s} {ns:10.1f} ns  ({rate:8.3f} M/s){extra}")
    calibration = [name for name in ns_per_item
                   if name in CALIBRATION_BENCHMARKS]
    if calibration:
        print("calibration fit, per fit (median of the repetitions):")
        for name in calibration:
            print(f"  {name:32s} {ns_per_item[name] * 1e-6:10.3f} ms")
    print("ratios (same run):")
    missed = 0
    for label, num, den, target, direction in TARGETS:
        if num not in ns_per_item or den not in ns_per_item:
            # A gated calibration or Modbus ratio with one side missing: its
            # benchmark failed (e.g. the scipy baseline could not run, the
            # backend faulted on the fake drives).
            if (target is not None
                    and (num in CALIBRATION_BENCHMARKS
                         or num.startswith("BM_ModbusBusCycle/"))
                    and (num in ns_per_item) != (den in ns_per_item)):
                print(f"  {label:56s}  a side failed  MISSED")
                missed += 1
            continue
        ratio = ns_per_item[num] / ns_per_item[den]
        if target is None:
            print(f"  {label:56s} {ratio:6.2f}  (no target)")
            continue
        ok = ratio <= target if direction == "max" else ratio >= target
        rule = f"<= {target}" if direction == "max" else f">= {target}"
        print(f"  {label:56s} {ratio:6.2f}  target {rule:7s} "
              f"{'met' if ok else 'MISSED'}")
        missed += not ok
    calibration_fit = option(argv, "--calibration-fit")
    if calibration_fit:
        missed += report_solution(calibration_fit)
    if check and missed:
        return 1
    return 0


def option(argv, name):
    for a in argv[1:]:
        if a.startswith(name + "="):
            return a[len(name) + 1:]
    return None


def max_diff(a, b, names):
    """(largest |a - b| over names, the name where it is)."""
    return max((abs(a[n] - b[n]), n) for n in names)


def report_solution(fit_path):
    """Prints how far the Ceres and scipy fits are apart; returns the number
    of missed targets (the gated pair: Calibrate() and GATED_SCIPY_FIT)."""
    with open(fit_path) as f:
        fit = json.load(f)
    scipy = {e["name"]: e for e in fit["scipy"]}
    print(f"calibration solution ({fit['samples']} samples, "
          f"{len(fit['free'])} free parameters), max |Ceres - scipy|: "
          f"lengths (with the frame's x, y); angles, also in mm at their "
          f"lever arm; predictions (model minus measured) over the samples:")
    if GATED_SCIPY_FIT not in scipy:
        print(f"  no scipy {GATED_SCIPY_FIT} fit in {fit_path}: MISSED")
        return 1
    radius = fit["max_measured_radius_mm"]
    missed = 0
    for c in fit["ceres"]:
        a = c["params"]
        for name, e in scipy.items():
            b = e["params"]
            dl, nl = max_diff(a, b, LENGTHS)
            do, _ = max_diff(a, b, OFFSETS)
            dr = abs(a["frame_rotation_rad"] - b["frame_rotation_rad"])
            dp = e["max_prediction_diff_mm"][c["name"]]
            label = f"  {c['name']} vs {name}:"
            line = (f"{label:34s} lengths {dl:.1e} mm ({nl}), offsets "
                    f"{do:.1e} rad ({do * ARM_MM:.1e} mm), rotation "
                    f"{dr:.1e} rad ({dr * radius:.1e} mm), predictions "
                    f"{dp:.1e} mm")
            if c["name"] == "calibrate" and name == GATED_SCIPY_FIT:
                ok = dl <= SOLUTION_TARGET_MM and dp <= SOLUTION_TARGET_MM
                missed += not ok
                line += (f"  target lengths, predictions <= "
                         f"{SOLUTION_TARGET_MM:g} mm "
                         f"{'met' if ok else 'MISSED'}")
            print(line)
    return missed


if __name__ == "__main__":
    sys.exit(main(sys.argv))
