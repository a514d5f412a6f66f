"""Faults through real d2deltad processes: each must end in a controlled
stop with nothing lost (docs/security.md, Reliability).

- a backend fault in the middle of a move (aborted, at rest);
- a client killed in the middle of a move (its lease lapses) and in the
  middle of a stream (its place is given back);
- SIGTERM in the middle of a move;
- a calibration apply interrupted by SIGKILL, again and again.
"""

import json
import os
import pathlib
import random
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
import urllib.request

import pytest

from conftest import BUILD, ServerProcess, shutdown_seconds

import d2delta  # noqa: E402
from d2delta.v1 import motion_service_pb2 as m

PY = "/usr/bin/python3"


def wait_for(predicate, timeout_s, what):
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def at_rest(robot, frames=5):
    """Joint speed below 1e-3 rad/s over `frames` state messages."""
    n = 0
    for s in robot.watch(interval_s=0.01):
        v = s.measured_joint_velocity
        speed = max(abs(v.theta1_rad_per_s), abs(v.theta4_rad_per_s))
        n = n + 1 if speed < 1e-3 else 0
        if n >= frames:
            return True
    return False


def test_a_backend_fault_mid_move_aborts_and_comes_to_rest(tmp_path):
    s = ServerProcess(log_path=str(tmp_path / "log"))
    try:
        with d2delta.connect(s.target) as robot:
            with robot.lease("faults"):
                robot.enable()
                moving = robot.move_line(20, -175, wait=False,
                                         tool_speed_mm_per_s=20)
                time.sleep(0.3)
                robot.inject_fault("drive_theta1")
                status = robot.wait(moving.motion_id, timeout_s=5, check=False)
                assert status.outcome == m.MOTION_OUTCOME_ABORTED
                assert "fault" in status.end_reason.lower()
                state = robot.state()
                assert state.controller_state == m.CONTROLLER_STATE_FAULT
                # The faulted drive is off and coasts (time constant 50 ms):
                # within half a second the arm is at rest and stays there.
                # (The simulated drives integrate on the wall clock: a loaded
                # machine only makes the sleeps longer, the coast no slower.)
                time.sleep(0.5)
                a = robot.state().measured_joints
                time.sleep(0.3)
                b = robot.state().measured_joints
                assert abs(a.theta1_rad - b.theta1_rad) < 1e-4
                assert abs(a.theta4_rad - b.theta4_rad) < 1e-4
                # Moves are refused until the fault is cleared and reset.
                with pytest.raises(d2delta.D2DeltaError):
                    robot.move_line(0, -155)
                robot.inject_fault("drive_theta1", clear=True)
                robot.reset_faults()
    finally:
        s.stop()


CLIENT = textwrap.dedent("""
    import sys, time
    sys.path.insert(0, sys.argv[2])
    import d2delta
    robot = d2delta.connect(sys.argv[1])
    robot._lease = robot.lease("doomed client", ttl_s=0.3)
    robot._lease.__enter__()
    robot.enable()
    status = robot.move_line(20, -175, wait=False, tool_speed_mm_per_s=10)
    print(status.motion_id, flush=True)
    for s in robot.watch(interval_s=0.01):  # a stream too
        pass
""")


def test_a_client_killed_mid_move_lets_its_lease_lapse_and_the_robot_stops(
        tmp_path, record_property):
    s = ServerProcess("--metrics", "127.0.0.1:0",
                      log_path=str(tmp_path / "log"))
    metrics = "http://" + re.search(r"metrics=(\S+)", s.log()).group(1) + \
        "/metrics"

    def streams_open():
        with urllib.request.urlopen(metrics, timeout=5) as r:
            for line in r.read().decode().splitlines():
                if line.startswith("d2delta_streams_open "):
                    return float(line.split()[1])
        return None

    try:
        script = tmp_path / "client.py"
        script.write_text(CLIENT)
        client = subprocess.Popen([PY, str(script), s.target,
                                   str(BUILD / "python")],
                                  stdout=subprocess.PIPE, text=True)
        motion_id = int(client.stdout.readline())
        with d2delta.connect(s.target) as robot:
            wait_for(lambda: streams_open() >= 1, 5, "the client's stream")
            time.sleep(0.2)
            assert robot.motion(motion_id).outcome == m.MOTION_OUTCOME_RUNNING
            killed_wall_s = time.time()
            killed = time.monotonic()
            client.send_signal(signal.SIGKILL)
            client.wait()
            status = robot.wait(motion_id, timeout_s=10, check=False)
            ended = time.monotonic() - killed
            assert status.outcome != m.MOTION_OUTCOME_SUCCEEDED
            assert "lease" in status.end_reason.lower(), status.end_reason
            # When the motion ended by the loop's clock (MotionStatus
            # end_time, on the real-time thread), not by when this process
            # got to hear of it: ttl 0.3 s after the last heartbeat (before
            # the kill, or one still in flight), then the brake from 10 mm/s
            # (a few ms): within 1 s of the kill. The wall-clock time to the
            # answer is reported.
            end_after_kill_s = status.end_time.ToNanoseconds() * 1e-9 - \
                killed_wall_s
            assert 0.0 < end_after_kill_s < 1.0, end_after_kill_s
            record_property("motion_end_after_kill_s", end_after_kill_s)
            record_property("wait_answer_after_kill_s", ended)
            assert at_rest(robot)
            # The lease is free for the next client, the stream's place back.
            with robot.lease("next client"):
                pass
            wait_for(lambda: streams_open() == 0, 5,
                     "the killed client's stream to be given back")
    finally:
        if client.poll() is None:
            client.kill()
        s.stop()


def test_sigterm_mid_move_stops_disables_and_exits_within_3_s(
        tmp_path, record_property):
    s = ServerProcess(log_path=str(tmp_path / "log"))
    robot = d2delta.connect(s.target)
    lease = robot.lease("sigterm")
    lease.__enter__()
    robot.enable()
    moving = robot.move_line(20, -175, wait=False, tool_speed_mm_per_s=50)
    time.sleep(0.2)
    assert robot.motion(moving.motion_id).outcome == m.MOTION_OUTCOME_RUNNING
    code, took = s.stop(signal.SIGTERM, timeout=10)
    assert code == 0
    log = s.log()
    # The 3 s budget (systemd's and compose's stop timeouts allow more) by
    # the server's own log: from the signal to its last line, so the time
    # this process took to see the exit does not count. The wall-clock
    # figure is reported.
    shutdown_s = shutdown_seconds(log)
    assert 0.0 <= shutdown_s < 3.0, shutdown_s
    record_property("shutdown_s", shutdown_s)
    record_property("sigterm_to_exit_s", took)
    shutdown = re.search(r"shutdown controller=(\S+) drives=(\S+) "
                         r"joint_speed_rad_per_s=(\S+)", log)
    assert shutdown, log[-2000:]
    assert shutdown.group(2) == "disabled"
    # Braked on the path, then powered off: what is left is the simulated
    # drive settling and coasting (time constant 50 ms), not motion.
    assert float(shutdown.group(3)) < 0.02
    assert "signal=15" in log
    try:
        robot.close()
    except Exception:  # noqa: BLE001 - the server is gone
        pass


def geometry_file(state_dir):
    path = pathlib.Path(state_dir) / "geometry.json"
    return json.loads(path.read_text()) if path.exists() else None


def test_an_interrupted_calibration_apply_leaves_a_whole_geometry(tmp_path):
    """SIGKILL the server at random moments while a client applies
    calibrations back to back; every restart must find the previous or the
    new geometry, whole, never a torn file."""
    state = tmp_path / "state"
    rng = random.Random(20261214)
    nominal = None
    applied = set()
    for round_ in range(8):
        s = ServerProcess(state_dir=state, log_path=str(tmp_path / "log"))
        with d2delta.connect(s.target, timeout=2) as robot:
            info = robot.info()
            if nominal is None:
                nominal = info.nominal_geometry.l2_mm
            l2 = info.geometry.l2_mm
            # What the restarted server uses is one of the applied values.
            assert l2 == nominal or any(abs(l2 - a) < 1e-12 for a in applied)
            on_disk = geometry_file(state)
            if on_disk is not None:
                assert abs(on_disk["l2_mm"] - l2) < 1e-12, on_disk
            stop = threading.Event()

            def apply_loop():
                k = 0
                with d2delta.connect(s.target, timeout=2) as r:
                    try:
                        with r.lease(f"apply {round_}"):
                            while not stop.is_set():
                                k += 1
                                value = nominal + 0.001 * (round_ * 1000 + k)
                                applied.add(value)
                                r.apply_calibration({"l2_mm": value},
                                                    source="fault test")
                    except Exception:  # noqa: BLE001 - killed under it
                        pass

            worker = threading.Thread(target=apply_loop)
            worker.start()
            time.sleep(rng.uniform(0.05, 0.4))
            s.proc.send_signal(signal.SIGKILL)
            s.proc.wait()
            stop.set()
            worker.join(timeout=10)
        leftovers = [p.name for p in state.iterdir()
                     if p.name.endswith(".tmp")]
        # A torn temporary may remain after a kill; the real file never is.
        on_disk = geometry_file(state)
        assert on_disk is None or "l2_mm" in on_disk, leftovers
    assert len(applied) > 8  # the kills did land between applies
