"""TLS, mutual TLS, bearer tokens and roles through real d2deltad processes
(docs/security.md). Certificates are made here with Debian's openssl.

The role table below is written from the issue's specification, not read
from the protos: every method of every service (walked from the
descriptors, so a new method cannot be missed) must be refused exactly for
the roles below its least role, and refused to callers without a valid
token."""

import hashlib
import json
import os
import pathlib
import signal
import ssl
import subprocess
import time
import urllib.error
import urllib.request

import grpc
import pytest

import connect_http
from conftest import BUILD, ROOT, ServerProcess, skip_or_fail

import d2delta  # noqa: E402  (conftest puts the package on sys.path)
from d2delta.v1 import access_pb2
from d2delta.v1 import calibration_service_pb2
from d2delta.v1 import cell_service_pb2
from d2delta.v1 import debug_service_pb2
from d2delta.v1 import kinematics_service_pb2
from d2delta.v1 import motion_service_pb2
from d2delta.v1 import robot_service_pb2
from d2delta.v1 import workspace_service_pb2

D2CTL = str(BUILD / "bin" / "d2ctl")
RANK = {"observer": 1, "operator": 2, "admin": 3}

# Methods above observer (everything else is observer: reads, planning,
# the state stream, and Stop).
OPERATOR = {
    "MotionService": {"AcquireLease", "RenewLease", "ReleaseLease", "Enable",
                      "Disable", "ResetFaults", "MoveJoints", "MoveLinear",
                      "MoveArc", "MovePath", "SetSpeedOverride", "Jog",
                      "CancelMotion", "StartJog", "UpdateJog", "EndJog"},
    "CalibrationService": {"CreateCalibrationJob", "CancelCalibrationJob"},
    "CellService": {"CreateTaughtPoint", "RenameTaughtPoint",
                    "DeleteTaughtPoint"},
}
ADMIN = {
    "CalibrationService": {"ApplyCalibration", "RollbackCalibration"},
    "CellService": {"CreateWorkFrame", "DeleteWorkFrame", "UpdateToolOffset"},
    "DebugService": {"InjectFault", "DelayReplies"},
    "MotionService": {"TakeOverLease"},
}
MODULES = [robot_service_pb2, kinematics_service_pb2, workspace_service_pb2,
           motion_service_pb2, debug_service_pb2, calibration_service_pb2,
           cell_service_pb2]


def expected_role(service, method):
    if method in ADMIN.get(service, ()):
        return "admin"
    if method in OPERATOR.get(service, ()):
        return "operator"
    return "observer"


def all_methods():
    out = []
    for module in MODULES:
        for service in module.DESCRIPTOR.services_by_name.values():
            for m in service.methods:
                out.append((service.name, m.name,
                            f"/{service.full_name}/{m.name}"))
    return out


# --- certificates -----------------------------------------------------------

def openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True,
                   capture_output=True)


def make_ca(d, name):
    openssl("req", "-x509", "-newkey", "ec", "-pkeyopt",
            "ec_paramgen_curve:prime256v1", "-nodes", "-keyout",
            f"{name}.key", "-out", f"{name}.pem", "-days", "2", "-subj",
            f"/CN={name}", cwd=d)


def make_cert(d, name, ca, days=2, san=None):
    openssl("req", "-newkey", "ec", "-pkeyopt",
            "ec_paramgen_curve:prime256v1", "-nodes", "-keyout",
            f"{name}.key", "-out", f"{name}.csr", "-subj", f"/CN={name}",
            cwd=d)
    ext = pathlib.Path(d) / f"{name}.ext"
    ext.write_text(f"subjectAltName={san}\n" if san else
                   "extendedKeyUsage=clientAuth\n")
    openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem",
            "-CAkey", f"{ca}.key", "-CAcreateserial", "-days", str(days),
            "-out", f"{name}.pem", "-extfile", ext.name, cwd=d)


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    d = tmp_path_factory.mktemp("pki")
    make_ca(d, "ca")
    make_ca(d, "otherca")
    make_cert(d, "server", "ca", san="DNS:localhost,IP:127.0.0.1")
    make_cert(d, "expiredserver", "ca", days=-1,
              san="DNS:localhost,IP:127.0.0.1")
    make_cert(d, "client", "ca")
    make_cert(d, "strangerclient", "otherca")
    make_cert(d, "expiredclient", "ca", days=-1)
    return d


# --- tokens -------------------------------------------------------------------

TOKENS = {"watcher": ("observer", "tok-observer-0123456789"),
          "cell-plc": ("operator", "tok-operator-0123456789"),
          "integrator": ("admin", "tok-admin-0123456789")}


def tokens_yaml(entries):
    lines = ["tokens:"]
    for name, (role, token) in entries.items():
        lines += [f"  - name: {name}", f"    role: {role}",
                  f"    sha256: {hashlib.sha256(token.encode()).hexdigest()}"]
    return "\n".join(lines) + "\n"


def write_config(d, name, text):
    path = pathlib.Path(d) / name
    path.write_text(text)
    return str(path)


@pytest.fixture(scope="module")
def auth_server(tmp_path_factory):
    d = tmp_path_factory.mktemp("auth")
    tokens = write_config(d, "tokens.yaml", tokens_yaml(TOKENS))
    config = write_config(d, "d2deltad.yaml",
                          f"auth:\n  tokens_file: {tokens}\n")
    # HTTP on too: the role walk runs over both protocols.
    s = ServerProcess("--config", config, "--http-listen", "127.0.0.1:0",
                      log_path=str(d / "server.log"))
    s.tokens_file = tokens
    yield s
    if s.proc.poll() is None:
        s.stop()


def raw_code(channel, path, metadata):
    """The status of calling `path` with one empty request message (every
    call type looks alike on the wire); None when a response arrived."""
    call = channel.stream_stream(path)(iter([b""]), metadata=metadata,
                                       timeout=5)
    try:
        for _ in call:
            call.cancel()
            return None
        return call.code()
    except grpc.RpcError as error:
        return error.code()


def bearer(token):
    return [("authorization", f"Bearer {token}")]


# --- roles ---------------------------------------------------------------------

def test_every_method_is_walked():
    methods = all_methods()
    # The services as the issue lists them, and more than a handful each.
    services = {s for s, _, _ in methods}
    assert services == {"RobotService", "KinematicsService",
                        "WorkspaceService", "MotionService", "DebugService",
                        "CalibrationService", "CellService"}
    assert len(methods) >= 50
    for service, names in list(OPERATOR.items()) + list(ADMIN.items()):
        known = {m for s, m, _ in methods if s == service}
        assert names <= known, names - known


def test_no_token_and_bad_tokens_are_unauthenticated(auth_server):
    with grpc.insecure_channel(auth_server.target) as channel:
        for _, _, path in all_methods():
            for metadata in ([], bearer("not-a-token"),
                             [("authorization", "Basic abc")],
                             [("authorization", "Bearer")]):
                assert raw_code(channel, path, metadata) == \
                    grpc.StatusCode.UNAUTHENTICATED, (path, metadata)


def test_each_role_is_refused_exactly_below_the_methods_role(auth_server):
    with grpc.insecure_channel(auth_server.target) as channel:
        for service, method, path in all_methods():
            needed = RANK[expected_role(service, method)]
            for name, (role, token) in TOKENS.items():
                code = raw_code(channel, path, bearer(token))
                if RANK[role] < needed:
                    assert code == grpc.StatusCode.PERMISSION_DENIED, \
                        (path, role, code)
                else:
                    assert code not in (grpc.StatusCode.PERMISSION_DENIED,
                                        grpc.StatusCode.UNAUTHENTICATED,
                                        grpc.StatusCode.UNIMPLEMENTED,
                                        grpc.StatusCode.INTERNAL,
                                        grpc.StatusCode.UNKNOWN), \
                        (path, role, code)


def http_code(url, path, client_streaming, server_streaming, token):
    """The gRPC code name of calling `path` over HTTP (Connect) with an
    empty request, or None when a response message arrived; for client
    streams also the error's reason."""
    if server_streaming or client_streaming:
        with connect_http.Stream(url, path, {}, token=token,
                                 timeout=10) as stream:
            if stream.first() is not None:
                return None, ""
            err = stream.error()
    else:
        status, _, body = connect_http.post(
            url, path, b"{}", token=token, timeout=10,
            extra_headers={"Connect-Timeout-Ms": "5000"})
        if status == 200:
            return None, ""
        err = connect_http.ConnectError(status, json.loads(body))
    return connect_http.GRPC_NAME[err.code], err.reason


def streaming_kinds():
    """(client_streaming, server_streaming) per method path, from the
    descriptors' proto form (the Python descriptor has no such flags)."""
    from google.protobuf import descriptor_pb2
    kinds = {}
    for module in MODULES:
        fd = descriptor_pb2.FileDescriptorProto()
        module.DESCRIPTOR.CopyToProto(fd)
        for service in fd.service:
            for m in service.method:
                kinds[f"/{fd.package}.{service.name}/{m.name}"] = (
                    m.client_streaming, m.server_streaming)
    return kinds


def test_the_role_walk_over_http_matches_grpc(auth_server):
    """Every method, every role, over the Connect protocol: the same
    decisions as over gRPC (one code path); client streams, which HTTP/1.1
    cannot carry, are refused with NOT_SUPPORTED only after the caller is
    known to be allowed."""
    url = auth_server.http_url
    kinds = streaming_kinds()
    for service, method, path in all_methods():
        client_streaming, server_streaming = kinds[path]
        needed = RANK[expected_role(service, method)]
        code, _ = http_code(url, path, client_streaming, server_streaming,
                            None)
        assert code == "UNAUTHENTICATED", (path, code)
        code, _ = http_code(url, path, client_streaming, server_streaming,
                            "not-a-token")
        assert code == "UNAUTHENTICATED", (path, code)
        for name, (role, token) in TOKENS.items():
            code, reason = http_code(url, path, client_streaming,
                                     server_streaming, token)
            if RANK[role] < needed:
                assert code == "PERMISSION_DENIED", (path, role, code)
            elif client_streaming:
                assert (code, reason) == ("UNIMPLEMENTED", "NOT_SUPPORTED"), \
                    (path, role, code, reason)
            else:
                assert code not in ("PERMISSION_DENIED", "UNAUTHENTICATED",
                                    "UNIMPLEMENTED", "INTERNAL", "UNKNOWN"), \
                    (path, role, code)


def test_robot_info_names_the_caller_and_its_role(auth_server):
    role_value = {"observer": access_pb2.ROLE_OBSERVER,
                  "operator": access_pb2.ROLE_OPERATOR,
                  "admin": access_pb2.ROLE_ADMIN}
    for name, (role, token) in TOKENS.items():
        with d2delta.connect(auth_server.target, token=token) as robot:
            info = robot.info()
        assert info.caller_name == name
        assert info.caller_role == role_value[role], (name, role)
        assert info.authentication_enabled
        # The same over HTTP.
        body = connect_http.call(auth_server.http_url,
                                 "/d2delta.v1.RobotService/GetRobotInfo",
                                 token=token)
        assert body["caller_role"] == access_pb2.Role.Name(role_value[role])
    s = ServerProcess()
    try:
        with d2delta.connect(s.target) as robot:
            info = robot.info()
        assert (info.caller_name, info.caller_role,
                info.authentication_enabled) == (
                    "anonymous", access_pb2.ROLE_ADMIN, False)
    finally:
        s.stop()


def test_denials_name_the_caller_and_the_roles_and_are_logged(auth_server):
    _, token = TOKENS["watcher"]
    with d2delta.connect(auth_server.target, token=token) as robot:
        robot.info()  # an observer may read
        with pytest.raises(d2delta.D2DeltaError) as error:
            with robot.lease("escalation attempt"):
                pass
        e = error.value
        assert e.code == grpc.StatusCode.PERMISSION_DENIED
        assert "needs the role operator" in e.message
        assert '"watcher" is observer' in e.message
        assert e.reason == "ROLE_INSUFFICIENT"
    with d2delta.connect(auth_server.target, token="wrong") as robot:
        with pytest.raises(d2delta.D2DeltaError) as error:
            robot.info()
        assert error.value.code == grpc.StatusCode.UNAUTHENTICATED
        assert error.value.reason == "TOKEN_INVALID"
    log = auth_server.log()
    assert "denied method=d2delta.v1.MotionService/AcquireLease " \
           "caller=watcher" in log
    for _, token in TOKENS.values():
        assert token not in log
    assert "wrong" not in log.replace("wrong token", "")


def test_health_is_open_and_stop_is_audited(auth_server):
    out = subprocess.run([D2CTL, "--target", auth_server.target, "health"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 0 and out.stdout.strip() == "SERVING"
    _, token = TOKENS["watcher"]
    with d2delta.connect(auth_server.target, token=token) as robot:
        robot.stop()
    time.sleep(0.1)
    assert "stop category=" in auth_server.log()
    assert "caller=watcher" in auth_server.log().split("stop category=")[-1]


def test_operator_moves_with_d2ctl_token_from_the_environment(auth_server):
    _, token = TOKENS["cell-plc"]
    env = dict(os.environ, D2DELTA_TOKEN=token)
    # The role walk's empty SetSpeedOverride left the override at 0 %.
    out = subprocess.run([D2CTL, "--target", auth_server.target, "override",
                          "100"], capture_output=True, text=True, timeout=20,
                         env=env)
    assert out.returncode == 0, out.stderr
    out = subprocess.run([D2CTL, "--target", auth_server.target, "enable"],
                         capture_output=True, text=True, timeout=20, env=env)
    assert out.returncode == 0, out.stderr
    out = subprocess.run([D2CTL, "--target", auth_server.target, "move",
                          "line", "5", "-150"], capture_output=True,
                         text=True, timeout=30, env=env)
    assert out.returncode == 0, out.stderr
    with d2delta.connect(auth_server.target, token=token) as robot:
        tool = robot.state().tool
        assert abs(tool.x_mm - 5) < 0.01 and abs(tool.y_mm + 150) < 0.01
    out = subprocess.run([D2CTL, "--target", auth_server.target, "info"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode != 0 and "UNAUTHENTICATED" in out.stderr


def test_sighup_reloads_the_tokens_and_a_broken_file_keeps_the_old(
        auth_server):
    path = pathlib.Path(auth_server.tokens_file)
    original = path.read_text()
    new = dict(TOKENS, newcomer=("observer", "tok-newcomer-0123456789"))
    del new["integrator"]
    try:
        path.write_text(tokens_yaml(new))
        auth_server.proc.send_signal(signal.SIGHUP)
        deadline = time.monotonic() + 5
        while "reloaded" not in auth_server.log():
            assert time.monotonic() < deadline, auth_server.log()
            time.sleep(0.05)
        with d2delta.connect(auth_server.target,
                             token="tok-newcomer-0123456789") as robot:
            robot.info()
        with d2delta.connect(auth_server.target,
                             token=TOKENS["integrator"][1]) as robot:
            with pytest.raises(d2delta.D2DeltaError) as error:
                robot.info()
            assert error.value.code == grpc.StatusCode.UNAUTHENTICATED
        path.write_text("tokens:\n  - name: x\n    role: superuser\n"
                        f"    sha256: {'0' * 64}\n")
        auth_server.proc.send_signal(signal.SIGHUP)
        deadline = time.monotonic() + 5
        while "reload failed" not in auth_server.log():
            assert time.monotonic() < deadline, auth_server.log()
            time.sleep(0.05)
        assert 'role "superuser" is not known' in auth_server.log()
        with d2delta.connect(auth_server.target,
                             token="tok-newcomer-0123456789") as robot:
            robot.info()  # the previous table is still in force
    finally:
        path.write_text(original)
        auth_server.proc.send_signal(signal.SIGHUP)
        time.sleep(0.2)


def test_d2ctl_token_new_prints_a_token_and_its_hash(tmp_path):
    out = subprocess.run([D2CTL, "token", "new", "line-2", "operator"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    token = lines[1].strip()
    assert token.startswith("d2d_") and len(token) == 4 + 64
    entry = "\n".join(lines[3:])
    assert f"sha256: {hashlib.sha256(token.encode()).hexdigest()}" in entry
    tokens = write_config(tmp_path, "tokens.yaml", "tokens:\n" + entry + "\n")
    config = write_config(tmp_path, "c.yaml", f"auth:\n  tokens_file: {tokens}\n")
    s = ServerProcess("--config", config, log_path=str(tmp_path / "log"))
    try:
        with d2delta.connect(s.target, token=token) as robot:
            robot.info()
    finally:
        s.stop()


def test_a_bad_tokens_file_stops_the_start(tmp_path):
    tokens = write_config(tmp_path, "tokens.yaml",
                          "tokens:\n  - name: a\n    role: operator\n"
                          "    sha256: abc123\n")
    config = write_config(tmp_path, "c.yaml", f"auth:\n  tokens_file: {tokens}\n")
    with pytest.raises(RuntimeError, match=r"tokens\[0\]\.sha256 \(a\)"):
        ServerProcess("--config", config)


# --- TLS ----------------------------------------------------------------------

def tls_config(pki, extra=""):
    return (f"tls:\n  cert_file: {pki}/server.pem\n"
            f"  key_file: {pki}/server.key\n{extra}")


@pytest.fixture(scope="module")
def tls_server(pki):
    s = ServerProcess("--config", write_config(pki, "tls.yaml",
                                               tls_config(pki)),
                      log_path=str(pki / "tls.log"))
    yield s
    s.stop()


def test_tls_serves_clients_that_trust_the_ca(tls_server, pki):
    with d2delta.connect(tls_server.target, tls_ca=str(pki / "ca.pem")) as r:
        assert abs(r.fk(0.2, -0.1).tool.x_mm + 4.801082059) < 1e-8
    out = subprocess.run([D2CTL, "--target", tls_server.target, "--tls-ca",
                          str(pki / "ca.pem"), "fk", "0.2", "-0.1"],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 0 and "-4.801082" in out.stdout, out.stderr


@pytest.mark.parametrize("how", ["plaintext", "other CA"])
def test_tls_refuses_plaintext_and_an_untrusted_server(tls_server, pki, how):
    kwargs = {} if how == "plaintext" else {"tls_ca": str(pki / "otherca.pem")}
    with d2delta.connect(tls_server.target, timeout=2, **kwargs) as r:
        with pytest.raises(d2delta.D2DeltaError) as error:
            r.info()
        assert error.value.code == grpc.StatusCode.UNAVAILABLE


def s_client(target, *args):
    # errors="replace": after a handshake s_client prints what the server
    # sent, and the server's HTTP/2 SETTINGS frame is binary (it arrives
    # before s_client exits, or not, by timing).
    host, port = target.rsplit(":", 1)
    return subprocess.run(
        ["openssl", "s_client", "-connect", f"{host}:{port}", "-alpn", "h2",
         *args], input="", capture_output=True, text=True, errors="replace",
        timeout=10)


def test_tls_is_1_2_or_newer(tls_server):
    # The client is allowed TLS 1.1 explicitly (security level 0): only the
    # server can refuse it.
    # A completed handshake shows the server's certificate.
    old = s_client(tls_server.target, "-tls1_1", "-cipher", "DEFAULT@SECLEVEL=0")
    assert "BEGIN CERTIFICATE" not in old.stdout
    assert "Cipher    : 0000" in old.stdout, old.stdout + old.stderr
    new = s_client(tls_server.target, "-tls1_2")
    assert "BEGIN CERTIFICATE" in new.stdout, new.stdout + new.stderr
    assert "Protocol  : TLSv1.2" in new.stdout


@pytest.fixture(scope="module")
def mtls_server(pki):
    extra = f"  client_ca_file: {pki}/ca.pem\n  require_client_cert: true\n"
    s = ServerProcess("--config", write_config(pki, "mtls.yaml",
                                               tls_config(pki, extra)),
                      log_path=str(pki / "mtls.log"))
    yield s
    s.stop()


def test_mutual_tls_accepts_a_client_certificate_of_its_ca(mtls_server, pki):
    with d2delta.connect(mtls_server.target, tls_ca=str(pki / "ca.pem"),
                         tls_cert=str(pki / "client.pem"),
                         tls_key=str(pki / "client.key")) as r:
        r.info()


@pytest.mark.parametrize("client", [None, "strangerclient", "expiredclient"])
def test_mutual_tls_refuses_missing_foreign_and_expired_certs(
        mtls_server, pki, client):
    kwargs = {"tls_ca": str(pki / "ca.pem")}
    if client:
        kwargs.update(tls_cert=str(pki / f"{client}.pem"),
                      tls_key=str(pki / f"{client}.key"))
    with d2delta.connect(mtls_server.target, timeout=2, **kwargs) as r:
        with pytest.raises(d2delta.D2DeltaError) as error:
            r.info()
        assert error.value.code == grpc.StatusCode.UNAVAILABLE


def test_tls_and_tokens_together_with_the_ts_example(pki, tmp_path):
    """The TypeScript example (client/ts/examples/fk_ik.ts, compiled by the
    build against @d2delta/client) over gRPC with TLS and a token from the
    environment, as d2ctl takes them."""
    example = BUILD / "ts" / "examples" / "fk_ik.js"
    if not example.exists():
        skip_or_fail(f"{example} not built (the build's d2delta_ts_package target)")
    tokens = write_config(tmp_path, "tokens.yaml", tokens_yaml(TOKENS))
    config = write_config(tmp_path, "c.yaml", tls_config(pki) +
                          f"auth:\n  tokens_file: {tokens}\n")
    s = ServerProcess("--config", config, log_path=str(tmp_path / "log"))
    try:
        env = dict(os.environ, D2DELTA_TLS_CA=str(pki / "ca.pem"),
                   D2DELTA_TOKEN=TOKENS["watcher"][1], D2DELTA_TARGET=s.target)
        node = subprocess.run(["node", str(example), "grpc"],
                              capture_output=True, text=True, timeout=60,
                              env=env)
        assert node.returncode == 0, node.stdout + node.stderr
        del env["D2DELTA_TOKEN"]
        node = subprocess.run(["node", str(example), "grpc"],
                              capture_output=True, text=True, timeout=60,
                              env=env)
        assert node.returncode != 0 and "UNAUTHENTICATED" in \
            node.stdout + node.stderr
    finally:
        s.stop()


def https_context(pki, client=None):
    ctx = ssl.create_default_context(cafile=str(pki / "ca.pem"))
    if client:
        ctx.load_cert_chain(str(pki / f"{client}.pem"),
                            str(pki / f"{client}.key"))
    return ctx


def https_fk(url, ctx):
    req = urllib.request.Request(
        url + "d2delta.v1.KinematicsService/ForwardKinematics", data=b"{}",
        headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10, context=ctx) as r:
        return r.status, json.loads(r.read())


def test_https_uses_the_same_certificate_and_tls_floor(pki, tmp_path):
    config = write_config(tmp_path, "https.yaml", tls_config(pki) +
                          "http:\n  listen_address: 127.0.0.1:0\n")
    s = ServerProcess("--config", config, http=True,
                      log_path=str(tmp_path / "log"))
    try:
        assert s.http_url.startswith("https://127.0.0.1:")
        url = s.http_url.replace("127.0.0.1", "localhost")
        status, body = https_fk(url, https_context(pki))
        assert status == 200 and "configuration" in body
        # A client that does not trust the cell's CA refuses the server.
        with pytest.raises(urllib.error.URLError):
            https_fk(url, ssl.create_default_context())
        # Plain HTTP on the HTTPS port gets no API answer.
        with pytest.raises(Exception):
            connect_http.call(s.http_url.replace("https", "http"),
                              "/d2delta.v1.KinematicsService/"
                              "ForwardKinematics", timeout=5)
        host_port = s.http_url.split("//")[1].rstrip("/")
        old = s_client(host_port, "-tls1_1", "-cipher", "DEFAULT@SECLEVEL=0")
        assert "BEGIN CERTIFICATE" not in old.stdout
        new = s_client(host_port, "-tls1_2")
        assert "BEGIN CERTIFICATE" in new.stdout, new.stdout + new.stderr
    finally:
        s.stop()


def test_https_with_mutual_tls_wants_a_client_certificate(pki, tmp_path):
    extra = f"  client_ca_file: {pki}/ca.pem\n  require_client_cert: true\n"
    config = write_config(tmp_path, "mhttps.yaml", tls_config(pki, extra) +
                          "http:\n  listen_address: 127.0.0.1:0\n")
    s = ServerProcess("--config", config, http=True,
                      log_path=str(tmp_path / "log"))
    try:
        url = s.http_url.replace("127.0.0.1", "localhost")
        status, _ = https_fk(url, https_context(pki, "client"))
        assert status == 200
        for client in (None, "strangerclient"):
            with pytest.raises((urllib.error.URLError, ssl.SSLError,
                                ConnectionError)):
                https_fk(url, https_context(pki, client))
    finally:
        s.stop()


@pytest.mark.parametrize("case,match", [
    ("expired", "has expired"),
    ("mismatch", "does not belong to the certificate"),
    ("missing", "cannot be read"),
    ("ca-less", "needs tls.client_ca_file"),
    ("plaintext", "not a loopback address"),
])
def test_bad_tls_settings_stop_the_start(pki, tmp_path, case, match):
    text = {
        "expired": f"tls:\n  cert_file: {pki}/expiredserver.pem\n"
                   f"  key_file: {pki}/expiredserver.key\n",
        "mismatch": f"tls:\n  cert_file: {pki}/server.pem\n"
                    f"  key_file: {pki}/client.key\n",
        "missing": f"tls:\n  cert_file: {pki}/nothere.pem\n"
                   f"  key_file: {pki}/server.key\n",
        "ca-less": tls_config(pki, "  require_client_cert: true\n"),
        "plaintext": "listen_address: 0.0.0.0:0\n",
    }[case]
    config = write_config(tmp_path, "c.yaml", text)
    out = subprocess.run([str(BUILD / "bin" / "d2deltad"), "--config", config,
                          "--state-dir", str(tmp_path / "state")],
                         capture_output=True, text=True, timeout=10)
    assert out.returncode == 2 and match in out.stderr, out.stderr


# --- audit trail -------------------------------------------------------------

def test_the_audit_trail_names_who_did_what_and_the_result(auth_server):
    import json
    _, operator = TOKENS["cell-plc"]
    with d2delta.connect(auth_server.target, token=operator) as robot:
        robot.set_speed_override(100)
        robot.fk(0.1, 0.1)  # a read: not audited
        with robot.lease("audit test"):
            robot.enable()
            robot.move_line(0, -160)
    with d2delta.connect(auth_server.target,
                         token=TOKENS["watcher"][1]) as robot:
        with pytest.raises(d2delta.D2DeltaError):
            robot.move_line(0, -150)
    path = pathlib.Path(auth_server.state_dir) / "audit.log"
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert lines, "no audit lines"
    for line in lines:
        assert set(line) == {"time", "caller", "peer", "method", "code",
                             "message", "request", "response"}
        assert not line["method"].endswith("/ForwardKinematics")
        for _, token in TOKENS.values():
            assert token not in json.dumps(line)

    def find(method, **fields):
        return [x for x in lines if x["method"] == method and
                all(x[k] == v for k, v in fields.items())]

    move = find("d2delta.v1.MotionService/MoveLinear", caller="cell-plc",
                code="OK")
    assert move and "y_mm: -160" in move[-1]["request"]
    assert "motion_id" in move[-1]["response"]
    assert find("d2delta.v1.MotionService/AcquireLease", caller="cell-plc",
                code="OK")
    assert find("d2delta.v1.MotionService/Enable", caller="cell-plc")
    assert find("d2delta.v1.MotionService/Stop", caller="watcher", code="OK")
    denied = find("d2delta.v1.MotionService/MoveLinear", caller="(refused)",
                  code="PERMISSION_DENIED")
    assert denied and '"watcher" is observer' in denied[-1]["message"]
    # The role walk's unauthenticated calls are there too.
    assert find("d2delta.v1.CalibrationService/ApplyCalibration",
                code="UNAUTHENTICATED")


def test_the_method_table_in_the_api_docs_is_current():
    """docs/api.md "Every method" is what scripts/api_table.py makes of the
    protos: a new method or a changed role cannot leave it behind."""
    import importlib.util
    root = pathlib.Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location(
        "api_table", root / "scripts" / "api_table.py")
    api_table = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(api_table)
    assert api_table.table() in (root / "docs" / "api.md").read_text()
