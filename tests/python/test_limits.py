"""Server-side bounds through real d2deltad processes (docs/security.md,
Limits): streams per client and in all, a state stream that is not read is
dropped without the server's memory growing, WaitMotion without a deadline
gets the server's."""

import hashlib
import pathlib
import time

import grpc
import pytest

from conftest import ServerProcess

import d2delta  # noqa: E402
from d2delta.v1 import motion_service_pb2 as m
from d2delta.v1 import motion_service_pb2_grpc as mg
from google.protobuf import duration_pb2


def config(tmp_path, text, name="c.yaml"):
    path = pathlib.Path(tmp_path) / name
    path.write_text(text)
    return str(path)


def open_state_stream(channel, metadata=(), interval_s=0.01):
    stub = mg.MotionServiceStub(channel)
    interval = duration_pb2.Duration()
    interval.FromNanoseconds(int(interval_s * 1e9))
    return stub.StreamState(m.StreamStateRequest(interval=interval),
                            metadata=metadata, timeout=30)


def first(stream):
    """The first message, or the RpcError the stream ended with."""
    try:
        return next(stream)
    except grpc.RpcError as error:
        return error


def rss_kb(pid):
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError("no VmRSS")


def test_streams_per_client_are_bounded_and_given_back(tmp_path):
    s = ServerProcess("--config", config(
        tmp_path, "limits:\n  max_streams_per_client: 3\n"
                  "  max_streams_total: 5\n"), log_path=str(tmp_path / "log"))
    try:
        with grpc.insecure_channel(s.target) as channel:
            streams = [open_state_stream(channel) for _ in range(3)]
            for st in streams:
                assert isinstance(first(st), m.StreamStateResponse)
            fourth = first(open_state_stream(channel))
            assert isinstance(fourth, grpc.RpcError)
            assert fourth.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
            assert "limits.max_streams_per_client = 3" in fourth.details()
            # Jogs and IK streams count too.
            with pytest.raises(grpc.RpcError) as error:
                mg.MotionServiceStub(channel).Jog(iter([]), timeout=5)
            assert error.value.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
            # A closed stream gives its place back.
            streams[0].cancel()
            deadline = time.monotonic() + 5
            while True:
                again = first(open_state_stream(channel))
                if isinstance(again, m.StreamStateResponse):
                    break
                assert time.monotonic() < deadline, again
                time.sleep(0.05)
            assert "stream refused method=StreamState" in s.log()
            for st in streams[1:]:
                st.cancel()
    finally:
        s.stop()


def test_streams_in_all_are_bounded_across_callers(tmp_path):
    tokens = {"a": "token-a-0123456789", "b": "token-b-0123456789"}
    (tmp_path / "tokens.yaml").write_text("tokens:\n" + "".join(
        f"  - name: {n}\n    role: observer\n"
        f"    sha256: {hashlib.sha256(t.encode()).hexdigest()}\n"
        for n, t in tokens.items()))
    s = ServerProcess("--config", config(
        tmp_path, f"auth:\n  tokens_file: {tmp_path}/tokens.yaml\n"
                  "limits:\n  max_streams_per_client: 3\n"
                  "  max_streams_total: 5\n"), log_path=str(tmp_path / "log"))
    try:
        with grpc.insecure_channel(s.target) as channel:
            open_ = []
            for name in ("a", "a", "a", "b", "b"):
                st = open_state_stream(
                    channel, [("authorization", f"Bearer {tokens[name]}")])
                assert isinstance(first(st), m.StreamStateResponse), name
                open_.append(st)
            # b has 2 of its 3, but the server is at its 5.
            sixth = first(open_state_stream(
                channel, [("authorization", f"Bearer {tokens['b']}")]))
            assert isinstance(sixth, grpc.RpcError)
            assert sixth.code() == grpc.StatusCode.RESOURCE_EXHAUSTED
            assert "limits.max_streams_total = 5" in sixth.details()
            for st in open_:
                st.cancel()
    finally:
        s.stop()


def test_a_state_stream_that_is_not_read_is_dropped(tmp_path):
    s = ServerProcess("--config", config(
        tmp_path, "limits:\n  stalled_stream_timeout: 1s\n"),
        log_path=str(tmp_path / "log"))
    try:
        # A slow client with a small receive window (64 KiB, no BDP
        # growth): it fills within a second at 1 kHz.
        small_window = [("grpc.http2.bdp_probe", 0),
                        ("grpc.http2.lookahead_bytes", 65536)]
        with grpc.insecure_channel(s.target, small_window) as channel:
            # 1 kHz and never read: the flow-control window fills, then the
            # server's write waits. Several at once, to give memory a chance
            # to grow if the server queued for them.
            stalled = [open_state_stream(channel, interval_s=0.001)
                       for _ in range(4)]
            time.sleep(0.5)
            rss_before = rss_kb(s.proc.pid)
            deadline = time.monotonic() + 20
            while s.log().count("dropped StreamState") < 4:
                assert time.monotonic() < deadline, s.log()[-2000:]
                time.sleep(0.1)
            rss_after = rss_kb(s.proc.pid)
            assert "not read for 1 s (limits.stalled_stream_timeout)" in s.log()
            # Reading now: what was in flight, then the end.
            with pytest.raises(grpc.RpcError) as error:
                for _ in stalled[0]:
                    pass
            assert error.value.code() == grpc.StatusCode.CANCELLED
            # Flat memory: no per-message queue grew while they stalled.
            assert rss_after - rss_before < 4096, (rss_before, rss_after)
            # A reading client on the same server is served meanwhile.
            with d2delta.connect(s.target) as robot:
                assert robot.state().cycle > 0
    finally:
        s.stop()


def test_wait_motion_without_a_deadline_gets_the_servers(tmp_path,
                                                       record_property):
    s = ServerProcess("--config", config(
        tmp_path, "limits:\n  default_wait_timeout: 0.5s\n"))
    try:
        with d2delta.connect(s.target) as robot:
            with robot.lease("limits test"):
                robot.enable()
                moving = robot.move_line(20, -170, wait=False,
                                         tool_speed_mm_per_s=5)
                stub = mg.MotionServiceStub(robot._channel)
                start = time.monotonic()
                with pytest.raises(grpc.RpcError) as error:
                    stub.WaitMotion(m.WaitMotionRequest(
                        motion_id=moving.motion_id))  # no timeout
                took = time.monotonic() - start
                # The server's default, not the client's (it set none) nor
                # the motion's end (4 s away): the server's own message.
                # Never before the 0.5 s; how much later on a loaded machine
                # is reported, not judged.
                assert error.value.code() == grpc.StatusCode.DEADLINE_EXCEEDED
                assert "at the call's deadline" in error.value.details()
                assert took > 0.4, took
                record_property("wait_took_s", took)
                robot.stop()
    finally:
        s.stop()
