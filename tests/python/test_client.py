"""The Python client against a real d2deltad: values from paper-notes,
errors with their codes and fields, batches, streams, shutdown."""

import math
import random

import grpc
import pytest

import d2delta
from d2delta.v1 import types_pb2 as types

from conftest import ServerProcess, shutdown_seconds, skip_or_fail


def test_health_and_info(robot):
    assert robot.health() == "SERVING"
    assert robot.health("d2delta.v1.KinematicsService") == "SERVING"
    info = robot.info()
    assert info.geometry.l1_mm == pytest.approx(57.927)
    assert info.geometry.l5_mm - info.geometry.l6_mm == pytest.approx(31.112)
    assert info.backend == "sim"
    assert info.geometry.assembly_mode == types.ASSEMBLY_MODE_DOWN


# paper-notes reference values (default geometry, lower assembly mode).
@pytest.mark.parametrize("q, o", [
    ((0.0, 0.0), (0.000000000, -132.764792950)),
    ((math.pi / 4, math.pi / 4), (-79.069240590, -109.098143290)),
    ((0.2, -0.1), (-4.801082059, -124.382498598)),
])
def test_fk_reference_values(robot, q, o):
    pose = robot.fk(*q)
    assert pose.tool.x_mm == pytest.approx(o[0], abs=5e-10)
    assert pose.tool.y_mm == pytest.approx(o[1], abs=5e-10)


def test_ik_reference_values(robot):
    q = robot.ik(10, -150)
    assert q.theta1_rad == pytest.approx(-0.367604772570, abs=5e-13)
    assert q.theta4_rad == pytest.approx(0.202245426175, abs=5e-13)
    q = robot.ik(0, -155)
    assert q.theta1_rad == pytest.approx(-0.357538958623, abs=5e-13)
    assert q.theta4_rad == pytest.approx(-q.theta1_rad, abs=1e-15)


def test_ik_all_gives_four_modes_one_within_limits(robot):
    solutions = robot.ik_all(10, -150)
    assert len(solutions) == 4
    assert sum(s.within_limits for s in solutions) == 1


def test_round_trip_through_the_server(robot):
    rng = random.Random(3)
    for _ in range(200):
        q = (rng.uniform(-math.pi / 2, math.pi / 4),
             rng.uniform(-math.pi / 4, math.pi / 2))
        pose = robot.fk(*q)
        back = robot.ik(pose.tool.x_mm, pose.tool.y_mm)
        assert back.theta1_rad == pytest.approx(q[0], abs=1e-9)
        assert back.theta4_rad == pytest.approx(q[1], abs=1e-9)


@pytest.mark.parametrize("x, field", [(float("nan"), "tool.x_mm"),
                                      (float("inf"), "tool.x_mm")])
def test_non_finite_input_is_invalid_argument_naming_the_field(robot, x, field):
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.ik(x, -150)
    assert err.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert err.value.reason == "NOT_FINITE"
    assert err.value.field == field
    assert field in err.value.message


def test_unreachable_is_out_of_range_with_the_excess(robot):
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.ik(0, -300)
    assert err.value.code == grpc.StatusCode.OUT_OF_RANGE
    assert err.value.reason == "BEYOND_REACH"
    assert "by 90.732 mm" in err.value.message


def test_joint_limit_names_joint_and_excess(robot):
    o = robot.fk(1.0, 0.0).tool  # theta1 beyond pi/4 by 0.214602
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.ik(o.x_mm, o.y_mm)
    assert err.value.code == grpc.StatusCode.OUT_OF_RANGE
    assert err.value.reason == "JOINT_LIMIT"
    assert err.value.field == "tool.theta1_rad"
    assert "0.214602" in err.value.message


def test_huge_values_are_errors_not_crashes(robot):
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.ik(1e300, -1e300)
    assert err.value.code == grpc.StatusCode.OUT_OF_RANGE
    # FK of any finite angle is defined (angles are periodic): finite output
    # or a reach error, never NaN.
    try:
        pose = robot.fk(1e300, 0.0)
        assert math.isfinite(pose.tool.x_mm) and math.isfinite(pose.tool.y_mm)
    except d2delta.D2DeltaError as err:
        assert err.code == grpc.StatusCode.OUT_OF_RANGE


def test_batch_ik_matches_scalar_calls(robot):
    rng = random.Random(4)
    xs = [rng.uniform(-150, 150) for _ in range(500)]
    ys = [rng.uniform(-220, -80) for _ in range(500)]
    t1, t4, statuses = robot.batch_ik(xs, ys)
    assert len(t1) == len(t4) == len(statuses) == 500
    for i in range(0, 500, 25):
        if statuses[i] == types.POINT_STATUS_OK:
            q = robot.ik(xs[i], ys[i])
            assert t1[i] == pytest.approx(q.theta1_rad, abs=1e-12)
            assert t4[i] == pytest.approx(q.theta4_rad, abs=1e-12)
        else:
            with pytest.raises(d2delta.D2DeltaError):
                robot.ik(xs[i], ys[i])
    assert (statuses == types.POINT_STATUS_OK).sum() > 100


def test_empty_mismatched_and_oversized_batches_are_rejected(robot):
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.batch_ik([], [])
    assert err.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert err.value.field == "x_mm"
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.batch_ik([1.0, 2.0], [1.0])
    assert err.value.field == "y_mm"
    limit = robot.info().max_batch_points
    with pytest.raises(d2delta.D2DeltaError) as err:
        robot.batch_ik([0.0] * (limit + 1), [-150.0] * (limit + 1))
    assert err.value.code == grpc.StatusCode.INVALID_ARGUMENT
    assert str(limit) in err.value.message


def test_stream_ik_answers_each_chunk_in_order(robot):
    chunks = [([10.0, 0.0], [-150.0, -155.0]), ([0.0], [-300.0])]
    answers = list(robot.stream_ik(chunks))
    assert len(answers) == 2
    assert answers[0][0][0] == pytest.approx(-0.367604772570, abs=5e-13)
    assert list(answers[1].statuses) == [types.POINT_STATUS_UNREACHABLE]


def test_workspace_queries(robot):
    corners = robot.workspace_extremes()
    paper = {"A": (-132.6, -90.2), "B": (132.6, -90.2), "C": (0, -100),
             "D": (0, -209)}
    for c in corners:
        assert math.dist((c.tool.x_mm, c.tool.y_mm), paper[c.name]) <= 0.15
    boundary = robot.workspace_boundary()
    assert boundary.bounding_box.x_max_mm == pytest.approx(132.7, abs=0.05)
    assert robot.check_arc((0, -155), 20).inside
    segment = robot.check_segment((0, -155), (0, -250))
    assert not segment.inside
    reach = robot.reach(0, -300)
    assert not reach.reachable
    assert reach.excess_unit == "mm"


def test_unknown_enum_value_is_invalid_argument(server):
    from d2delta.v1 import kinematics_service_pb2 as k
    from d2delta.v1 import kinematics_service_pb2_grpc as kg
    with grpc.insecure_channel(server.target) as channel:
        stub = kg.KinematicsServiceStub(channel)
        with pytest.raises(grpc.RpcError) as err:
            stub.ForwardKinematics(k.ForwardKinematicsRequest(assembly_mode=7))
        assert err.value.code() == grpc.StatusCode.INVALID_ARGUMENT
        assert "assembly_mode = 7" in err.value.details()


def test_sigterm_stops_within_three_seconds(record_property):
    s = ServerProcess()
    with d2delta.connect(s.target) as r:
        assert r.health() == "SERVING"
    code, seconds = s.stop(timeout=10)
    assert code == 0
    # The 3 s by the server's log (conftest.shutdown_seconds); the time
    # until this process saw the exit is reported.
    shutdown_s = shutdown_seconds(s.log())
    assert 0.0 <= shutdown_s < 3.0, shutdown_s
    record_property("sigterm_to_exit_s", seconds)


def test_bad_config_is_rejected_at_start(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("listen_address: 127.0.0.1:0\ngeometry:\n  l2_mm: -3\n")
    import subprocess
    from conftest import BUILD
    out = subprocess.run([str(BUILD / "bin" / "d2deltad"), "--config",
                          str(bad), "--state-dir", str(tmp_path / "s")],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 2
    assert "geometry.l2_mm" in out.stderr and "> 0" in out.stderr
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("listen_adress: 127.0.0.1:0\n")
    out = subprocess.run([str(BUILD / "bin" / "d2deltad"), "--config",
                          str(unknown)], capture_output=True, text=True,
                         timeout=10)
    assert out.returncode == 2
    assert "listen_adress" in out.stderr


def test_reflection_lists_every_service(server):
    # ServerReflectionRequest{list_services: ""} is field 7, length 0. The
    # reply names each service; checking the bytes avoids needing the
    # reflection stubs, which Debian's python3-grpcio does not ship.
    with grpc.insecure_channel(server.target) as channel:
        call = channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=lambda b: b, response_deserializer=lambda b: b)
        replies = list(call(iter([b"\x3a\x00"]), timeout=5))
    assert len(replies) == 1
    for name in (b"d2delta.v1.RobotService", b"d2delta.v1.KinematicsService",
                 b"d2delta.v1.WorkspaceService", b"grpc.health.v1.Health"):
        assert name in replies[0], name


def test_d2ctl_workspace_picture_renders(server, tmp_path):
    import shutil
    import subprocess
    import xml.etree.ElementTree as ET
    from conftest import BUILD
    svg = tmp_path / "workspace.svg"
    out = subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                          server.target, "workspace", "--svg", str(svg),
                          "--pose-theta1", "-0.3", "--pose-theta4", "0.5"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    root = ET.parse(svg).getroot()  # well-formed XML
    ns = {"s": "http://www.w3.org/2000/svg"}
    boundary = root.find(".//s:polygon[@id='boundary']", ns)
    assert boundary is not None
    assert len(boundary.get("points").split()) > 500
    cells = root.findall(".//s:g[@id='cells']/s:rect", ns)
    assert len(cells) > 2000  # shaded by condition number
    labels = "".join(t.text or "" for t in root.iter("{%s}text" % ns["s"]))
    for name in ("A (-132.7, -90.3)", "B (132.7, -90.3)", "C (0.0, -99.9)",
                 "D (0.0, -208.9)"):
        assert name in labels
    if not shutil.which("rsvg-convert"):
        skip_or_fail("needs rsvg-convert (librsvg2-bin) to render the SVG")
    # Rendered: a PNG of the SVG's size.
    png = tmp_path / "workspace.png"
    subprocess.run(["rsvg-convert", str(svg), "-o", str(png)], check=True,
                   timeout=30)
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    width = int.from_bytes(data[16:20], "big")
    height = int.from_bytes(data[20:24], "big")
    assert width > 800 and height > 600
    assert len(data) > 30000  # a real picture, not an empty canvas


def test_d2ctl_negative_numbers_json_and_exit_codes(server):
    import json
    import subprocess
    from conftest import BUILD
    d2ctl = [str(BUILD / "bin" / "d2ctl"), "--target", server.target]
    out = subprocess.run(d2ctl + ["--json", "ik", "10", "-150"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 0, out.stderr
    joints = json.loads(out.stdout)["solutions"][0]["joints"]
    assert joints["theta1_rad"] == pytest.approx(-0.367604772570, abs=5e-13)
    assert subprocess.run(d2ctl + ["ik", "0", "-300"], capture_output=True,
                          timeout=10).returncode == 3
    assert subprocess.run(d2ctl + ["reach", "0", "-300"], capture_output=True,
                          timeout=10).returncode == 1
    assert subprocess.run(d2ctl + ["fk", "nan", "0"], capture_output=True,
                          timeout=10).returncode == 2
    dead = subprocess.run([str(BUILD / "bin" / "d2ctl"), "--target",
                           "127.0.0.1:1", "--timeout", "1", "health"],
                          capture_output=True, timeout=10)
    assert dead.returncode == 4


def test_d2ctl_global_options_go_anywhere(server):
    """--json, --target, --timeout ... before, after or between commands
    (docs/api.md: `d2ctl info --json`); negative positionals stay numbers
    and an option no command takes is still a usage error."""
    import json
    import subprocess
    from conftest import BUILD
    d2ctl = str(BUILD / "bin" / "d2ctl")

    def run(*args):
        return subprocess.run([d2ctl, *args], capture_output=True, text=True,
                              timeout=10)

    # fk: the paper-notes value at (0.2, -0.1), with every global option
    # after the command, between its positionals, or before it.
    for args in (["fk", "0.2", "-0.1", "--json", "--target", server.target,
                  "--timeout", "5"],
                 ["fk", "--json", "0.2", f"--target={server.target}", "-0.1"],
                 ["--target", server.target, "--json", "fk", "0.2", "-0.1"]):
        out = run(*args)
        assert out.returncode == 0, (args, out.stderr)
        tool = json.loads(out.stdout)["configuration"]["tool"]
        assert tool["x_mm"] == pytest.approx(-4.801082059, abs=5e-10), args
        assert tool["y_mm"] == pytest.approx(-124.382498598, abs=5e-10), args
    # ... and back through the IK (negative numbers first).
    out = run("ik", f"{tool['x_mm']!r}", f"{tool['y_mm']!r}", "--json",
              "--target", server.target)
    assert out.returncode == 0, out.stderr
    joints = json.loads(out.stdout)["solutions"][0]["joints"]
    assert joints["theta1_rad"] == pytest.approx(0.2, abs=1e-12)
    assert joints["theta4_rad"] == pytest.approx(-0.1, abs=1e-12)

    out = run("info", "--json", "--target", server.target)
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    assert info["geometry"]["l1_mm"] == pytest.approx(57.927)
    assert info["backend"] == "sim"

    # Between nested commands, and after them (--json in the cell
    # commands is the global option now).
    out = run("calibrate", "--json", "--target", server.target, "list")
    assert out.returncode == 0, out.stderr
    versions = json.loads(out.stdout)["versions"]
    assert versions[0]["version"] == 0
    assert versions[0]["geometry"]["l1_mm"] == pytest.approx(57.927)
    out = run("--target", server.target, "point", "list", "--json")
    assert out.returncode == 0, out.stderr
    assert "points" in json.loads(out.stdout)
    out = run("point", "--json", "list", "--target", server.target)
    assert out.returncode == 0, out.stderr
    assert "points" in json.loads(out.stdout)

    # A global option after the command is applied, not merely accepted:
    # the dead address and the short deadline are used.
    dead = run("health", "--target", "127.0.0.1:1", "--timeout", "1")
    assert dead.returncode == 4, dead.stderr

    # Still usage errors (2), named: an option no command has, one of
    # another command (ik's --all), a missing value, an extra positional.
    for args, wrong in ((["fk", "0.2", "--bogus", "-0.1"], "--bogus"),
                        (["point", "list", "--bogus"], "--bogus"),
                        (["fk", "0.2", "-0.1", "--all"], "--all"),
                        (["fk", "0.2", "-0.1", "0.3"], "0.3")):
        out = run("--target", server.target, *args)
        assert out.returncode == 2, (args, out.stdout, out.stderr)
        assert f"The following argument was not expected: {wrong}" in \
            out.stderr, (args, out.stderr)
        assert out.stdout == "", args
    out = run("--target", server.target, "fk", "0.2", "-0.1", "--timeout")
    assert out.returncode == 2 and "--timeout" in out.stderr, out.stderr

    # Each command's help says so.
    out = run("fk", "--help")
    assert out.returncode == 0, out.stderr
    assert "may come before or after any command" in out.stdout


def test_the_python_example_runs(server):
    import os
    import subprocess
    import sys
    from conftest import ROOT
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    out = subprocess.run(
        [sys.executable,
         str(ROOT / "client" / "python" / "examples" / "kinematics_tour.py"),
         server.target], capture_output=True, text=True, timeout=30, env=env)
    assert out.returncode == 0, out.stderr
    assert "two turns of the 20 mm circle: inside" in out.stdout
    assert "OUT_OF_RANGE (BEYOND_REACH)" in out.stdout
