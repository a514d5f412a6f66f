"""A stream that a server or proxy ends with CANCELLED raises
CallCancelledError in both clients; only the CANCELLED of our own
close() ends a stream quietly. Truth: the real server's state stream,
forwarded by a proxy in this process that cancels it after a few
messages (as a proxy that gives up does), and the messages received."""

import asyncio
import threading
from concurrent import futures

import grpc
import pytest

import d2delta
import d2delta.aio

HANG_GUARD_S = 60.0
FORWARDED = 3


class CancellingProxy(grpc.GenericRpcHandler):
    """Forwards StreamState from the real server for FORWARDED messages,
    then ends the call with CANCELLED."""

    def __init__(self, upstream):
        self._upstream = upstream

    def service(self, details):
        if not details.method.endswith("/StreamState"):
            return None
        forward = self._upstream.unary_stream(details.method)

        def handle(request, context):
            stream = forward(request)
            for _, message in zip(range(FORWARDED), stream):
                yield message
            stream.cancel()
            context.abort(grpc.StatusCode.CANCELLED, "the proxy gave up")
        return grpc.unary_stream_rpc_method_handler(handle)


@pytest.fixture
def proxy(server):
    upstream = grpc.insecure_channel(server.target)
    relay = grpc.server(futures.ThreadPoolExecutor(max_workers=4))
    relay.add_generic_rpc_handlers([CancellingProxy(upstream)])
    port = relay.add_insecure_port("127.0.0.1:0")
    relay.start()
    yield f"127.0.0.1:{port}"
    relay.stop(None)
    upstream.close()


def test_a_proxys_cancelled_raises_in_the_sync_client(proxy):
    states = []
    with d2delta.connect(proxy) as robot:
        with pytest.raises(d2delta.CallCancelledError) as e:
            for state in robot.watch(0.01, timeout_s=HANG_GUARD_S):
                states.append(state)
    assert len(states) == FORWARDED
    assert "the proxy gave up" in e.value.message


def test_a_proxys_cancelled_raises_in_the_aio_client(proxy):
    async def main():
        states = []
        async with d2delta.aio.connect(proxy) as robot:
            with pytest.raises(d2delta.CallCancelledError):
                async for state in robot.watch(0.01):
                    states.append(state)
        assert len(states) == FORWARDED
    asyncio.run(asyncio.wait_for(main(), HANG_GUARD_S))


def test_close_ends_an_open_stream_quietly(server):
    robot = d2delta.connect(server.target)
    first = threading.Event()
    ended = []

    def watch():
        for _ in robot.watch(0.01):
            first.set()
        ended.append("quietly")
    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    assert first.wait(HANG_GUARD_S)
    robot.close()
    watcher.join(HANG_GUARD_S)
    assert ended == ["quietly"]
