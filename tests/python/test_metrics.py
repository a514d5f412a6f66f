"""GET /metrics (Prometheus text format) through a real d2deltad: the counts
are checked against calls this test made itself."""

import re
import time
import urllib.request

import grpc
import pytest

from conftest import ServerProcess

import d2delta  # noqa: E402
from d2delta.v1 import motion_service_pb2 as m


@pytest.fixture(scope="module")
def metered(tmp_path_factory):
    d = tmp_path_factory.mktemp("metrics")
    s = ServerProcess("--metrics", "127.0.0.1:0", log_path=str(d / "log"))
    match = re.search(r"metrics=(\S+)", s.log())
    assert match and match.group(1) != "off", s.log()
    s.metrics_url = f"http://{match.group(1)}/metrics"
    yield s
    s.stop()


def scrape(server):
    with urllib.request.urlopen(server.metrics_url, timeout=5) as r:
        assert r.headers["Content-Type"].startswith("text/plain; version=0.0.4")
        text = r.read().decode()
    samples = {}
    types = {}
    for line in text.splitlines():
        if line.startswith("# TYPE "):
            _, _, name, kind = line.split()
            types[name] = kind
        elif line and not line.startswith("#"):
            key, value = line.rsplit(" ", 1)
            samples[key] = float(value)
    return samples, types


def value(samples, name, **labels):
    want = ",".join(f'{k}="{v}"' for k, v in labels.items())
    return samples.get(f"{name}{{{want}}}" if labels else name)


FK = "d2delta.v1.KinematicsService/ForwardKinematics"
IK = "d2delta.v1.KinematicsService/InverseKinematics"


def test_calls_are_counted_by_method_and_code(metered):
    before, _ = scrape(metered)
    with d2delta.connect(metered.target) as robot:
        for _ in range(3):
            robot.fk(0.2, -0.1)
        with pytest.raises(d2delta.D2DeltaError):
            robot.ik(0, -300)  # unreachable: OUT_OF_RANGE
    after, types = scrape(metered)
    fk = value(after, "d2delta_rpc_requests_total", method=FK, code="OK",
               protocol="grpc")
    fk0 = value(before, "d2delta_rpc_requests_total", method=FK, code="OK",
                protocol="grpc") or 0
    assert fk - fk0 == 3
    assert value(after, "d2delta_rpc_requests_total", method=IK,
                 code="OUT_OF_RANGE", protocol="grpc") == 1
    assert types["d2delta_rpc_requests_total"] == "counter"
    assert types["d2delta_rpc_duration_seconds"] == "histogram"
    # The histogram is cumulative and ends at the count.
    buckets = sorted(
        (float(re.search(r'le="([^"]+)"', k).group(1).replace("+Inf", "inf")),
         v) for k, v in after.items()
        if k.startswith("d2delta_rpc_duration_seconds_bucket") and FK in k)
    counts = [v for _, v in buckets]
    assert counts == sorted(counts)
    assert buckets[-1][0] == float("inf")
    assert counts[-1] == value(after, "d2delta_rpc_duration_seconds_count",
                               method=FK, protocol="grpc")
    assert value(after, "d2delta_rpc_duration_seconds_sum", method=FK,
                 protocol="grpc") > 0


def test_the_control_loop_faults_leases_and_streams(metered):
    with d2delta.connect(metered.target) as robot:
        # Each scrape between two state reads: the loop's own cycle
        # counter (RobotState.cycle) brackets what the metric may say.
        before_first = robot.state().cycle
        first, _ = scrape(metered)
        after_first = robot.state().cycle
        time.sleep(0.2)
        with robot.lease("metrics"):
            robot.enable()
            robot.inject_fault("drive_theta1")
            deadline = time.monotonic() + 5
            while robot.state().controller_state != m.CONTROLLER_STATE_FAULT:
                assert time.monotonic() < deadline
                time.sleep(0.02)
            robot.inject_fault("drive_theta1", clear=True)
            robot.reset_faults()
        watch = robot.watch(interval_s=0.01)
        next(watch)  # one stream open
        before_second = robot.state().cycle
        second, _ = scrape(metered)
        after_second = robot.state().cycle
        watch.close()
    # The cycle counter counts the loop's cycles: between the brackets
    # (a published state may be a cycle or two old), whatever the load.
    cycles = second["d2delta_control_loop_cycles_total"] - \
        first["d2delta_control_loop_cycles_total"]
    assert before_second - after_first - 2 <= cycles <= \
        after_second - before_first + 2, (cycles, before_first, after_first,
                                          before_second, after_second)
    assert before_second > after_first  # the loop ran meanwhile
    assert value(second, "d2delta_control_loop_lateness_seconds",
                 quantile="0.99") >= 0
    assert "d2delta_control_loop_late_cycles_total" in second
    assert value(second, "d2delta_faults_total", cause="backend_fault") == \
        (value(first, "d2delta_faults_total", cause="backend_fault") or 0) + 1
    # Acquire and release: two changes.
    assert second["d2delta_lease_changes_total"] - \
        first["d2delta_lease_changes_total"] == 2
    assert second["d2delta_streams_open"] >= 1
    states = [v for k, v in second.items()
              if k.startswith("d2delta_controller_state{")]
    assert len(states) == 5 and sum(states) == 1  # one-hot
    assert second["d2delta_audit_lines_total"] > \
        first["d2delta_audit_lines_total"]


def test_metrics_are_off_unless_asked_for(tmp_path):
    s = ServerProcess(log_path=str(tmp_path / "log"))
    try:
        assert "metrics=off" in s.log()
    finally:
        s.stop()
