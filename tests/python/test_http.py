"""HTTP/JSON (the Connect protocol) served by d2deltad itself (issue 18):
the same handlers as gRPC, reached by plain HTTP as any language would
(urllib, curl). Results are checked against the gRPC API and against
kinematic truth (FK of the IK answer), errors against the protocol's
rules (connectrpc.com/docs/protocol)."""

import gzip
import json
import math
import socket
import struct
import subprocess
import time
import urllib.error
import urllib.request

import grpc
import pytest

import connect_http as ch
from conftest import ServerProcess, shutdown_seconds

import d2delta
from d2delta.v1 import kinematics_service_pb2 as kin
from d2delta.v1 import motion_service_pb2 as mot

IK = "/d2delta.v1.KinematicsService/InverseKinematics"
FK = "/d2delta.v1.KinematicsService/ForwardKinematics"
STOP = "/d2delta.v1.MotionService/Stop"
STATE = "/d2delta.v1.MotionService/StreamState"


@pytest.fixture(scope="module")
def web(tmp_path_factory):
    d = tmp_path_factory.mktemp("http")
    s = ServerProcess("--http-listen", "127.0.0.1:0", "--metrics",
                      "127.0.0.1:0", log_path=str(d / "server.log"))
    yield s
    if s.proc.poll() is None:
        s.stop()


def port_of(url):
    return int(url.rstrip("/").rsplit(":", 1)[1])


# --- unary calls ---------------------------------------------------------------

def test_the_curl_example_of_the_docs_solves_ik_like_grpc(web):
    # The command as docs/http.md shows it, with this server's port.
    out = subprocess.run(
        ["curl", "-sS", "-d", '{"tool":{"x_mm":10,"y_mm":-150}}', "-H",
         "content-type: application/json",
         f"{web.http_url}d2delta.v1.KinematicsService/InverseKinematics"],
        check=True, capture_output=True, text=True, timeout=10).stdout
    answer = json.loads(out)
    (sol,) = answer["solutions"]
    # Proto field names, enums by name, defaults printed.
    assert sol["working_mode"] == {"left": "ELBOW_MODE_OUT",
                                   "right": "ELBOW_MODE_OUT"}
    assert sol["within_limits"] is True
    q = sol["joints"]
    # The same numbers as over gRPC...
    with d2delta.connect(web.target) as robot:
        grpc_q = robot.ik(10, -150)
    assert q["theta1_rad"] == pytest.approx(grpc_q.theta1_rad, abs=1e-12)
    assert q["theta4_rad"] == pytest.approx(grpc_q.theta4_rad, abs=1e-12)
    # ...and they are right: FK over HTTP takes them back to the point.
    fk = ch.call(web.http_url, FK, {"joints": q})
    tool = fk["configuration"]["tool"]
    assert tool["x_mm"] == pytest.approx(10, abs=1e-9)
    assert tool["y_mm"] == pytest.approx(-150, abs=1e-9)


def test_binary_proto_bodies_work_both_ways(web):
    req = kin.InverseKinematicsRequest()
    req.tool.x_mm, req.tool.y_mm = -20.0, -170.0
    status, headers, body = ch.post(web.http_url, IK, req.SerializeToString(),
                                    content_type="application/proto")
    assert status == 200
    assert headers["Content-Type"] == "application/proto"
    resp = kin.InverseKinematicsResponse.FromString(body)
    fk = kin.ForwardKinematicsRequest()
    fk.joints.CopyFrom(resp.solutions[0].joints)
    status, _, body = ch.post(web.http_url, FK, fk.SerializeToString(),
                              content_type="application/proto")
    tool = kin.ForwardKinematicsResponse.FromString(body).configuration.tool
    assert (tool.x_mm, tool.y_mm) == pytest.approx((-20.0, -170.0), abs=1e-9)


def test_lower_camel_names_are_accepted_too(web):
    # Canonical protobuf JSON parsers take both spellings.
    a = ch.call(web.http_url, IK, {"tool": {"xMm": 5, "yMm": -160}})
    b = ch.call(web.http_url, IK, {"tool": {"x_mm": 5, "y_mm": -160}})
    assert a == b


def test_get_serves_side_effect_free_methods_only(web):
    msg = {"joints": {"theta1_rad": 0.1, "theta4_rad": 0.2}}
    status, body = ch.get(web.http_url, FK, msg)
    assert status == 200
    plain = json.loads(body)
    status, body = ch.get(web.http_url, FK, msg, use_base64=True)
    assert status == 200 and json.loads(body) == plain
    post = ch.call(web.http_url, FK, msg)
    assert post == plain
    # Stop changes the robot: GET is refused with 405 and Allow: POST.
    req = urllib.request.Request(
        web.http_url.rstrip("/") + STOP + "?encoding=json&message=%7B%7D")
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=10)
    assert e.value.code == 405
    assert e.value.headers["Allow"] == "POST"
    assert json.loads(e.value.read())["code"] == "unimplemented"


def test_errors_are_connect_errors_with_the_same_reasons(web):
    with pytest.raises(ch.ConnectError) as e:
        ch.call(web.http_url, IK, {"tool": {"x_mm": 0, "y_mm": -350}})
    assert e.value.http_status == 400
    assert e.value.code == "out_of_range"
    assert e.value.reason == "BEYOND_REACH"
    # The gRPC client sees the same reason and message.
    with d2delta.connect(web.target) as robot:
        with pytest.raises(d2delta.D2DeltaError) as g:
            robot.ik(0, -350)
    assert g.value.reason == e.value.reason
    assert e.value.message in str(g.value)
    # Each detail carries its bytes too (base64, for typed clients).
    (info,) = [d for d in e.value.details if d["type"] == "google.rpc.ErrorInfo"]
    assert info["value"]


@pytest.mark.parametrize("body,needle", [
    (b'{"tool": 5}', "tool"),
    (b'{"no_such_field": 1}', "no_such_field"),
    (b'{"tool": {"x_mm": "ten"}}', "x_mm"),
    (b"not json", "d2delta.v1.InverseKinematicsRequest"),
    (b'\xff\xfe{"tool"', "d2delta.v1.InverseKinematicsRequest"),
])
def test_bad_json_is_invalid_argument_naming_the_body(web, body, needle):
    status, _, raw = ch.post(web.http_url, IK, body)
    assert status == 400
    err = json.loads(raw)
    assert err["code"] == "invalid_argument"
    assert needle in err["message"]
    info = ch.ConnectError(status, err)
    assert info.reason == "INVALID_VALUE"
    assert info.metadata["field"] == "body"


def test_bad_binary_is_invalid_argument_not_internal(web):
    status, _, raw = ch.post(web.http_url, IK, b"\xff\xff\xff\xff",
                             content_type="application/proto")
    assert status == 400
    assert json.loads(raw)["code"] == "invalid_argument"


def test_unknown_methods_content_types_and_sizes(web):
    status, _, raw = ch.post(web.http_url, "/d2delta.v1.KinematicsService/Nope")
    assert status == 404 and json.loads(raw)["code"] == "not_found"
    status, _, raw = ch.post(web.http_url, IK, b"{}",
                             content_type="text/plain")
    assert status == 415 and b"application/json" in raw
    # A server stream wants the streaming content type.
    status, _, raw = ch.post(web.http_url, STATE, b"{}")
    assert status == 415 and b"application/connect+json" in raw
    # Request bodies are not compressed: cpp-httplib would inflate them
    # without a bound (a gzip bomb). Refused before the body is read.
    body = gzip.compress(b'{"tool": {"x_mm": 0, "y_mm": -160}}')
    for encoding in ("gzip", "br", "zstd"):
        status, _, raw = ch.post(web.http_url, IK, body,
                                 extra_headers={"Content-Encoding": encoding})
        assert status == 415 and b"identity only" in raw, (encoding, raw)
    # Larger than the limit (4 x limits.max_receive_message_bytes, 32 MiB):
    # refused before it is parsed.
    huge = b'{"points": [' + b"{}," * (12 << 20) + b"{}]}"
    try:
        status, _, _ = ch.post(web.http_url,
                               "/d2delta.v1.KinematicsService/"
                               "BatchForwardKinematics", huge, timeout=60)
        assert status == 413
    except (ConnectionError, urllib.error.URLError):
        pass  # the server may close the connection while we still send
    # Still serving.
    assert ch.call(web.http_url, FK, {"joints": {}})["configuration"]


def raw_exchange(url, request):
    port = port_of(url)
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        c.sendall(request)
        reply = b""
        while chunk := c.recv(65536):
            reply += chunk
    return reply


def test_bodies_need_a_length(web):
    # Without Content-Length cpp-httplib would read a body of any size.
    chunked = (f"POST {IK} HTTP/1.1\r\nHost: 127.0.0.1\r\n"
               "Content-Type: application/json\r\n"
               "Transfer-Encoding: chunked\r\n\r\n"
               "2\r\n{}\r\n0\r\n\r\n").encode()
    assert raw_exchange(web.http_url, chunked).startswith(b"HTTP/1.1 501")
    unsized = (f"POST {IK} HTTP/1.1\r\nHost: 127.0.0.1\r\n"
               "Content-Type: application/json\r\nConnection: close\r\n"
               "\r\n{}").encode()
    assert raw_exchange(web.http_url, unsized).startswith(b"HTTP/1.1 411")


def test_timeouts_come_from_connect_timeout_ms(web):
    status, _, raw = ch.post(
        web.http_url, IK, b"{}",
        extra_headers={"Connect-Timeout-Ms": "soon"})
    assert status == 400
    assert "Connect-Timeout-Ms" in json.loads(raw)["message"]
    # WaitMotion of the last motion with a 200 ms budget: the deadline, not
    # the server's 10 min default, ends it.
    with d2delta.connect(web.target) as robot:
        with robot.lease("test-http"):
            robot.enable()
            motion = robot.move_line(-30, -160, tool_speed_mm_per_s=5,
                                     wait=False)
            status, _, raw = ch.post(
                web.http_url, "/d2delta.v1.MotionService/WaitMotion",
                {"motion_id": str(motion.motion_id)},
                extra_headers={"Connect-Timeout-Ms": "200"})
            robot.stop()
    assert status == 504, raw
    assert json.loads(raw)["code"] == "deadline_exceeded"


# --- streams -------------------------------------------------------------------

def at_rest_state(target):
    """The RobotState once the arm has stopped moving (earlier tests may
    have left it braking)."""
    with d2delta.connect(target) as robot:
        for _ in range(100):
            now = robot.state()
            v = now.measured_joint_velocity
            if abs(v.theta1_rad_per_s) < 1e-9 and abs(v.theta4_rad_per_s) < 1e-9:
                return now
            time.sleep(0.05)
    raise AssertionError("the arm does not come to rest")


def test_state_streams_in_connect_envelopes(web):
    now = at_rest_state(web.target)
    with ch.Stream(web.http_url, STATE, {"interval": "0.02s"}) as s:
        assert s.status == 200
        assert s.headers["Content-Type"] == "application/connect+json"
        cycles = []
        for m in s:
            cycles.append(int(m["state"]["cycle"]))
            joints = m["state"]["measured_joints"]
            if len(cycles) == 5:
                break
    assert cycles == sorted(cycles) and len(set(cycles)) == 5
    # At rest: where gRPC said the robot is.
    assert joints["theta1_rad"] == pytest.approx(now.measured_joints.theta1_rad,
                                                 abs=1e-6)


def test_a_binary_stream_parses_as_the_proto(web):
    req = mot.StreamStateRequest()
    req.interval.FromMilliseconds(20)
    s = ch.Stream(web.http_url, STATE,
                  raw_body=ch.envelope(req.SerializeToString()),
                  content_type="application/connect+proto")
    with s:
        flags, payload = s.read_envelope()
        assert flags == 0
        state = mot.StreamStateResponse.FromString(payload).state
        assert state.cycle > 0
        assert math.isfinite(state.tool.x_mm)


def test_stream_errors_come_in_the_end_message(web):
    s = ch.Stream(web.http_url, "/d2delta.v1.MotionService/WatchMotion",
                  {"motion_id": "999999"})
    with s:
        assert s.status == 200
        assert s.first() is None
        err = s.error()
    assert err.code == "not_found" and err.reason == "UNKNOWN_ID"
    # A body that is not one envelope.
    s = ch.Stream(web.http_url, STATE, raw_body=b"\x00\x00\x00\x00\x09{}")
    with s:
        assert s.first() is None
        assert s.error().code == "invalid_argument"


@pytest.mark.parametrize("method,alternative", [
    ("/d2delta.v1.MotionService/Jog", "StartJog"),
    ("/d2delta.v1.KinematicsService/StreamInverseKinematics",
     "BatchInverseKinematics"),
])
def test_client_streams_name_the_unary_alternative(web, method, alternative):
    s = ch.Stream(web.http_url, method, {})
    with s:
        assert s.first() is None
        err = s.error()
    assert err.code == "unimplemented"
    assert err.reason == "NOT_SUPPORTED"
    assert alternative in err.message
    assert alternative in err.metadata["alternative"]


def test_a_jog_session_over_http_moves_the_tool(web):
    url = web.http_url
    lease = ch.call(url, "/d2delta.v1.MotionService/AcquireLease",
                    {"holder": "http-test", "ttl": "5s"})["lease"]["lease_id"]
    try:
        ch.call(url, "/d2delta.v1.MotionService/Enable", {"lease_id": lease})
        x0 = ch.call(url, "/d2delta.v1.MotionService/GetRobotState")[
            "state"]["tool"]["x_mm"]
        jog = ch.call(url, "/d2delta.v1.MotionService/StartJog",
                      {"lease_id": lease, "mode": "JOG_MODE_CARTESIAN",
                       "axis1_fraction": 0.5})
        for _ in range(8):
            time.sleep(0.1)
            ch.call(url, "/d2delta.v1.MotionService/UpdateJog",
                    {"lease_id": lease, "jog_id": jog["jog_id"],
                     "axis1_fraction": 0.5})
        ch.call(url, "/d2delta.v1.MotionService/EndJog",
                {"lease_id": lease, "jog_id": jog["jog_id"]})
        x1 = ch.call(url, "/d2delta.v1.MotionService/GetRobotState")[
            "state"]["tool"]["x_mm"]
        assert x1 > x0 + 1.0, (x0, x1)
    finally:
        ch.call(url, STOP)
        ch.call(url, "/d2delta.v1.MotionService/ReleaseLease",
                {"lease_id": lease})


# --- one code path: audit, metrics, peers ----------------------------------------

def audit_lines(server):
    with open(f"{server.state_dir}/audit.log") as f:
        return [json.loads(line) for line in f]


def test_audit_names_the_http_client_and_ignores_claimed_peers(web):
    ch.call(web.http_url, STOP)
    last = [e for e in audit_lines(web) if e["method"].endswith("/Stop")][-1]
    assert last["peer"].startswith("http:ipv4:127.0.0.1:")
    assert int(last["peer"].rsplit(":", 1)[1]) > 0
    # A gRPC client claiming to be an HTTP client is named by its own
    # address: the claim is believed only from the in-process channel.
    with grpc.insecure_channel(web.target) as channel:
        channel.unary_unary(
            "/d2delta.v1.MotionService/Stop")(
                b"", metadata=[("x-d2delta-http-peer", "http:ipv4:6.6.6.6:1")],
                timeout=5)
    last = [e for e in audit_lines(web) if e["method"].endswith("/Stop")][-1]
    assert last["peer"].startswith("ipv4:127.0.0.1:"), last


def test_metrics_carry_the_protocol(web):
    ch.call(web.http_url, FK, {"joints": {}})
    log = open(web.log_path).read()
    metrics = log.split("metrics=")[1].split()[0]
    text = urllib.request.urlopen(f"http://{metrics}/metrics",
                                  timeout=5).read().decode()
    assert ('d2delta_rpc_requests_total{method="d2delta.v1.KinematicsService/'
            'ForwardKinematics",code="OK",protocol="connect"}') in text


# --- the listener's own rules --------------------------------------------------

def test_pages_carry_a_content_security_policy(web):
    with urllib.request.urlopen(web.http_url, timeout=5) as r:
        assert r.status == 200
        csp = r.headers["Content-Security-Policy"]
        assert "default-src 'self'" in csp and "frame-ancestors 'none'" in csp
        assert r.headers["X-Content-Type-Options"] == "nosniff"


def test_a_foreign_host_name_is_refused_on_loopback(web):
    # DNS rebinding: a page of evil.example whose name now points at
    # 127.0.0.1 sends its own Host header.
    req = urllib.request.Request(web.http_url.rstrip("/") + FK, data=b"{}",
                                 headers={"Content-Type": "application/json",
                                          "Host": "evil.example:8080"})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=5)
    assert e.value.code == 421
    port = port_of(web.http_url)
    # A name that only starts like a loopback address is a name.
    req = urllib.request.Request(
        web.http_url.rstrip("/") + FK, data=b"{}",
        headers={"Content-Type": "application/json",
                 "Host": f"127.0.0.1.evil.example:{port}"})
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req, timeout=5)
    assert e.value.code == 421
    for host in (f"localhost:{port}", f"127.0.0.1:{port}"):
        req = urllib.request.Request(web.http_url.rstrip("/") + FK,
                                     data=b"{}", headers={
                                         "Content-Type": "application/json",
                                         "Host": host})
        assert urllib.request.urlopen(req, timeout=5).status == 200


def preflight(url, origin):
    req = urllib.request.Request(
        url.rstrip("/") + FK, method="OPTIONS",
        headers={"Origin": origin, "Access-Control-Request-Method": "POST",
                 "Access-Control-Request-Headers": "content-type"})
    try:
        with urllib.request.urlopen(req, timeout=5) as r:
            return r.status, r.headers
    except urllib.error.HTTPError as e:
        return e.code, e.headers


def test_cors_is_off_unless_origins_are_listed(web, tmp_path):
    status, headers = preflight(web.http_url, "http://elsewhere.example")
    assert status == 403 and "Access-Control-Allow-Origin" not in headers
    config = tmp_path / "cors.yaml"
    config.write_text("http:\n  listen_address: 127.0.0.1:0\n"
                      "  cors_allowed_origins: [\"http://hmi.example:3000\"]\n")
    s = ServerProcess("--config", str(config), http=True)
    try:
        status, headers = preflight(s.http_url, "http://hmi.example:3000")
        assert status == 204
        assert headers["Access-Control-Allow-Origin"] == \
            "http://hmi.example:3000"
        assert "authorization" in headers[
            "Access-Control-Allow-Headers"].lower()
        status, headers = preflight(s.http_url, "http://other.example")
        assert status == 403 and "Access-Control-Allow-Origin" not in headers
    finally:
        s.stop()


@pytest.mark.parametrize("text,match", [
    ("http:\n  listen_address: 0.0.0.0:0\n", "http.listen_address"),
    ("http:\n  listen_address: 127.0.0.1:0\n  cors_allowed_origins: [\"*\"]\n",
     "cors_allowed_origins[0]"),
    ("http:\n  listen_address: 127.0.0.1:0\n  max_streams: 16\n"
     "  max_threads: 10\n", "http.max_threads"),
])
def test_bad_http_settings_stop_the_start(tmp_path, text, match):
    from conftest import BUILD
    config = tmp_path / "bad.yaml"
    config.write_text(text)
    r = subprocess.run([str(BUILD / "bin" / "d2deltad"), "--config",
                        str(config), "--listen", "127.0.0.1:0",
                        "--state-dir", str(tmp_path / "state")],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2
    assert match in r.stderr


def test_stream_limit_and_stop_always_finds_a_thread(tmp_path):
    config = tmp_path / "limits.yaml"
    config.write_text("http:\n  listen_address: 127.0.0.1:0\n"
                      "  max_streams: 2\n  max_threads: 40\n")
    s = ServerProcess("--config", str(config), http=True)
    idle = []
    try:
        open_streams = [ch.Stream(s.http_url, STATE, {"interval": "0.05s"})
                        for _ in range(2)]
        for st in open_streams:
            assert st.first() is not None
        third = ch.Stream(s.http_url, STATE, {})
        assert third.first() is None
        err = third.error()
        assert err.code == "resource_exhausted"
        assert err.reason == "TOO_MANY_STREAMS"
        assert err.metadata["limit"] == "2"
        third.close()
        # A long poll (WaitMotion) holds a thread like a stream: it counts.
        status, _, raw = ch.post(s.http_url,
                                 "/d2delta.v1.MotionService/WaitMotion",
                                 {"motion_id": "1"})
        assert status == 429, raw
        assert ch.ConnectError(status, json.loads(raw)).reason == \
            "TOO_MANY_STREAMS"
        # Stalled clients: 30 connections that never send a request, each
        # holding a thread until the read timeout. Stop still gets one.
        port = port_of(s.http_url)
        for _ in range(30):
            idle.append(socket.create_connection(("127.0.0.1", port)))
        time.sleep(0.2)
        assert "request_cycle" in ch.call(s.http_url, STOP, timeout=10)
        for st in open_streams:
            st.close()
    finally:
        for c in idle:
            c.close()
        s.stop()


def test_closing_streams_abruptly_does_not_hurt_the_server(web):
    # A closed tab: the socket goes away mid-stream (RST), 10 times.
    port = port_of(web.http_url)
    body = ch.envelope(b'{"interval": "0.005s"}')
    for _ in range(10):
        c = socket.create_connection(("127.0.0.1", port))
        c.sendall((f"POST {STATE} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\n"
                   "Content-Type: application/connect+json\r\n"
                   f"Content-Length: {len(body)}\r\n\r\n").encode() + body)
        assert c.recv(64).startswith(b"HTTP/1.1 200")
        c.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER,
                     struct.pack("ii", 1, 0))
        c.close()
    time.sleep(0.3)
    assert web.proc.poll() is None
    assert ch.call(web.http_url, FK, {"joints": {}})["configuration"]


@pytest.mark.parametrize("raw", [
    b"GARBAGE\r\n\r\n",
    b"POST /d2delta.v1.KinematicsService/ForwardKinematics HTTP/1.1\r\n"
    b"Content-Length: 99999999999999999999\r\n\r\n",
    b"POST /d2delta.v1.MotionService/StreamState HTTP/1.1\r\n"
    b"Content-Type: application/connect+json\r\nContent-Length: 5\r\n\r\n"
    b"\x00\xff\xff\xff\xff",
    b"POST /d2delta.v1.MotionService/StreamState HTTP/1.1\r\n"
    b"Content-Type: application/connect+json\r\nContent-Length: 7\r\n\r\n"
    b"\x01\x00\x00\x00\x02{}",
    b"POST /d2delta.v1.KinematicsService/ForwardKinematics HTTP/1.1\r\n"
    b"Content-Type: application/json\r\nContent-Length: 20004\r\n\r\n" +
    b"[" * 10000 + b"]" * 10000 + b"\r\n",
    b"POST /d2delta.v1.KinematicsService/ForwardKinematics HTTP/1.1\r\n"
    b"Content-Type: application/json\r\nAuthorization: Bearer \x01\x02\r\n"
    b"Content-Length: 2\r\n\r\n{}",
    b"GET /../../../../etc/passwd HTTP/1.1\r\n\r\n",
], ids=["garbage", "huge-length", "huge-envelope", "compressed",
        "deep-json", "control-chars-in-token", "path-traversal"])
def test_hostile_requests_get_no_internal_and_no_crash(web, raw):  # noqa
    port = port_of(web.http_url)
    with socket.create_connection(("127.0.0.1", port), timeout=10) as c:
        c.sendall(raw)
        c.shutdown(socket.SHUT_WR)
        reply = b""
        while chunk := c.recv(65536):
            reply += chunk
    assert b'"internal"' not in reply and b"HTTP/1.1 500" not in reply
    assert b"root:" not in reply
    assert web.proc.poll() is None
    assert ch.call(web.http_url, FK, {"joints": {}})["configuration"]


def test_sigterm_ends_open_http_streams_and_exits_in_time(tmp_path):
    s = ServerProcess("--http-listen", "127.0.0.1:0",
                      log_path=str(tmp_path / "server.log"))
    stream = ch.Stream(s.http_url, STATE, {})
    assert stream.first() is not None
    # And a kept-alive connection, idle after a call, as browsers keep them.
    import http.client
    idle = http.client.HTTPConnection("127.0.0.1", port_of(s.http_url),
                                      timeout=10)
    idle.request("POST", FK, body=b"{}",
                 headers={"Content-Type": "application/json"})
    assert idle.getresponse().read()
    code, seconds = s.stop(timeout=10)
    assert code == 0
    # The stream was told why it ended.
    for _ in stream:
        pass
    assert stream.error().code == "unavailable"
    assert stream.error().reason == "SHUTTING_DOWN"
    assert 0.0 <= shutdown_seconds(s.log()) < 3.0
    idle.close()
