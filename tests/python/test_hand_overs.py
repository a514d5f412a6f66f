"""Calls that wait for the control loop never hold the server's RPC threads
(docs/dev/design.md, "Hand-overs"): through a real d2deltad, another process
keeps 24 preempting moves and 8 Enables in flight all the time while this
one calls FK and Stop. None of those may time out (each has 5 s, against
milliseconds when idle). Before issue 16, 16 such movers made FK calls time
out and a Stop not return within 10 s. The latencies are printed, not
gated (docs/dev/testing.md, "Real time")."""

import subprocess
import textwrap
import time

import grpc

from conftest import BUILD, ServerProcess

from d2delta.v1 import kinematics_service_pb2 as k
from d2delta.v1 import kinematics_service_pb2_grpc as kg
from d2delta.v1 import motion_service_pb2 as m
from d2delta.v1 import motion_service_pb2_grpc as mg

PY = "/usr/bin/python3"

LOAD = textwrap.dedent("""
    import sys, threading, time
    sys.path.insert(0, sys.argv[2])
    import grpc
    from d2delta.v1 import motion_service_pb2 as m
    from d2delta.v1 import motion_service_pb2_grpc as mg

    channel = grpc.insecure_channel(sys.argv[1])
    stub = mg.MotionServiceStub(channel)
    lease = stub.AcquireLease(m.AcquireLeaseRequest(
        holder="load", ttl={"seconds": 60}), timeout=10).lease.lease_id
    stub.Enable(m.EnableRequest(lease_id=lease), timeout=10)
    calls = [0]
    lock = threading.Lock()

    def mover(i):
        while True:
            req = m.MoveLinearRequest(lease_id=lease, preempt=True)
            req.move.target.x_mm = 20.0 if i % 2 else -20.0
            req.move.target.y_mm = -150.0
            try:
                stub.MoveLinear(req, timeout=10)
            except grpc.RpcError:
                pass  # preempted, superseded, stopped: the point is load
            with lock:
                calls[0] += 1

    def enabler():
        while True:
            try:
                stub.Enable(m.EnableRequest(lease_id=lease), timeout=10)
            except grpc.RpcError:
                pass
            with lock:
                calls[0] += 1

    for i in range(24):
        threading.Thread(target=mover, args=(i,), daemon=True).start()
    for _ in range(8):
        threading.Thread(target=enabler, daemon=True).start()
    while True:
        with lock:
            n = calls[0]
        print(n, flush=True)
        time.sleep(0.2)
""")


def test_fk_and_stop_get_through_24_preempting_movers_and_8_enablers():
    server = ServerProcess()
    load = subprocess.Popen(
        [PY, "-c", LOAD, server.target, str(BUILD / "python")],
        stdout=subprocess.PIPE, text=True)
    try:
        # The load is on: its calls are being answered.
        first = int(load.stdout.readline())
        while int(load.stdout.readline()) < first + 50:
            pass
        channel = grpc.insecure_channel(server.target)
        kin = kg.KinematicsServiceStub(channel)
        motion = mg.MotionServiceStub(channel)
        fk_s, stop_s = [], []
        for i in range(40):
            t = time.monotonic()
            kin.ForwardKinematics(
                k.ForwardKinematicsRequest(
                    joints={"theta1_rad": 0.2, "theta4_rad": -0.1}),
                timeout=5)
            fk_s.append(time.monotonic() - t)
            if i % 8 == 0:
                t = time.monotonic()
                motion.Stop(m.StopRequest(), timeout=5)
                stop_s.append(time.monotonic() - t)
        # Still loaded at the end.
        assert load.poll() is None
        print(f"under load: FK max {max(fk_s) * 1e3:.1f} ms, "
              f"Stop max {max(stop_s) * 1e3:.1f} ms")
        channel.close()
    finally:
        load.kill()
        load.wait()
        server.stop()
