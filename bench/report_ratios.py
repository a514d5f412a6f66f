#!/usr/bin/env python3
"""Prints benchmark ratios against baselines measured in the same run.

Reads Google Benchmark JSON (with repetitions, median aggregates) and checks
the targets of docs/performance.md. With --check, exits 1 if one is missed.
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
]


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
        name = b["run_name"] if "run_name" in b else b["name"]
        name = name.replace("/real_time", "")
        ns_per_item[name] = 1e9 / b["items_per_second"]
        counters[name] = {k: v for k, v in b.items() if k.endswith("_fraction")}
    print("per item: point, call, plan or waypoint (median of 3):")
    for name, ns in ns_per_item.items():
        extra = "".join(f"  {k}={v:g}" for k, v in counters[name].items())
        rate = 1e3 / ns
        print(f"  {name:32s} {ns:10.1f} ns  ({rate:8.3f} M/s){extra}")
    print("ratios (same run):")
    missed = 0
    for label, num, den, target, direction in TARGETS:
        if num not in ns_per_item or den not in ns_per_item:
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
    if check and missed:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
