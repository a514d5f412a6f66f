#!/usr/bin/python3
"""Summarises the JUnit XML of scripts/stress-test.sh's runs.

    stress_report.py DIR     DIR/run*/*.xml (GoogleTest, pytest, ctest)

Prints the tests that failed (with how many runs of how many), the tests
that were skipped, and for every reported figure (GoogleTest's
RecordProperty, pytest's record_property with a numeric value) the worst
value over all runs: the largest, or the smallest for rates (names ending in
"_hz") and minima ("_min", "min_", "slowest", "shortest"). Exit status 1 if
any test failed.
"""

import collections
import pathlib
import sys
import xml.etree.ElementTree as ET


def cases(path):
    """(name, outcome, {property: value}) of every test case in a file."""
    root = ET.parse(path).getroot()
    for case in root.iter("testcase"):
        name = case.get("classname", "") + "." + case.get("name", "")
        if case.find("failure") is not None or case.find("error") is not None:
            outcome = "failed"
        elif case.find("skipped") is not None or case.get("result") == \
                "skipped" or case.get("status") == "notrun":
            outcome = "skipped"
        else:
            outcome = "passed"
        props = {}
        for p in case.iter("property"):
            props[p.get("name")] = p.get("value")
        # GoogleTest writes RecordProperty as attributes of the testcase.
        for k, v in case.attrib.items():
            if k not in ("name", "classname", "status", "result", "time",
                         "timestamp", "file", "line"):
                props[k] = v
        yield name, outcome, props


def smaller_is_worse(prop):
    """Rates, and the minima tests report, are worst when smallest."""
    return (prop.endswith(("_min", "_hz")) or prop.startswith("min_") or
            "slowest" in prop or "shortest" in prop)


def main():
    top = pathlib.Path(sys.argv[1])
    run_dirs = sorted(p for p in top.glob("run*") if p.is_dir())
    outcomes = collections.defaultdict(collections.Counter)
    worst = {}
    for run in run_dirs:
        for xml in sorted(run.glob("*.xml")):
            try:
                found = list(cases(xml))
            except ET.ParseError as e:
                # A binary that crashed leaves no (or half an) XML file.
                outcomes[f"{xml.stem} (no report: {e})"]["failed"] += 1
                continue
            for name, outcome, props in found:
                outcomes[name][outcome] += 1
                for prop, value in props.items():
                    try:
                        x = float(value)
                    except (TypeError, ValueError):
                        continue
                    key = f"{name}: {prop}"
                    if key not in worst:
                        worst[key] = x
                    elif smaller_is_worse(prop):
                        worst[key] = min(worst[key], x)
                    else:
                        worst[key] = max(worst[key], x)
    total = sum(sum(c.values()) for c in outcomes.values())
    failed = {n: c for n, c in outcomes.items() if c["failed"]}
    skipped = {n: c for n, c in outcomes.items() if c["skipped"]}
    print(f"\nstress report: {len(run_dirs)} runs, {len(outcomes)} tests, "
          f"{total} test runs")
    print(f"failures: {sum(c['failed'] for c in failed.values())}")
    for name, c in sorted(failed.items()):
        print(f"  FAILED {c['failed']} of {sum(c.values())}: {name}")
    for name, c in sorted(skipped.items()):
        print(f"  skipped {c['skipped']} of {sum(c.values())}: {name}")
    if worst:
        print("worst reported figures over all runs:")
        for key in sorted(worst):
            print(f"  {key} = {worst[key]:g}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
