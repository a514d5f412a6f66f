#!/usr/bin/env python3
"""Prints benchmark ratios against baselines measured in the same run.

Reads Google Benchmark JSON (with repetitions, median aggregates) and checks
the targets of docs/performance.md. With --check, exits 1 if one is missed.
"""
import json
import sys

# (name, numerator, denominator, target, direction): ratio = time(num) /
# time(den); "max" means ratio <= target, "min" means ratio >= target.
TARGETS = [
    ("checked IK / bare closed-form IK", "BM_InverseKinematics",
     "BM_BareClosedFormIk", 1.5, "max"),
    ("Newton-Raphson IK / checked IK", "BM_NewtonIk", "BM_InverseKinematics",
     3.0, "min"),
    ("scalar IK loop / batch IK (per point)", "BM_ScalarIkLoop", "BM_BatchIk",
     1.5, "min"),
]


def main(argv):
    path = argv[1]
    check = "--check" in argv[2:]
    with open(path) as f:
        data = json.load(f)
    ns_per_item = {}
    counters = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name", "median") != "median":
            continue
        name = b["run_name"] if "run_name" in b else b["name"]
        ns_per_item[name] = 1e9 / b["items_per_second"]
        counters[name] = {k: v for k, v in b.items() if k.endswith("_fraction")}
    print("per point (median of 3):")
    for name, ns in ns_per_item.items():
        extra = "".join(f"  {k}={v:g}" for k, v in counters[name].items())
        print(f"  {name:32s} {ns:8.1f} ns{extra}")
    print("ratios (same run):")
    missed = 0
    for label, num, den, target, direction in TARGETS:
        ratio = ns_per_item[num] / ns_per_item[den]
        ok = ratio <= target if direction == "max" else ratio >= target
        rule = f"<= {target}" if direction == "max" else f">= {target}"
        print(f"  {label:40s} {ratio:6.2f}  target {rule:7s} "
              f"{'met' if ok else 'MISSED'}")
        missed += not ok
    if check and missed:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
