"""The whole real-hardware path without hardware: d2deltad with the modbus
backend on two fake CiA 402 drives (d2fakedrive, loopback Modbus TCP).
Truth: the planned path (the plan's own samples) for the tracking of a
circle; the drives' behaviour for faults: a dead drive process means stale
feedback (FAULT), and a server killed while moving leaves the drives to
their own watchdog, which a new server then reports as a drive fault."""

import os
import signal
import subprocess
import tempfile
import time

import pytest

from conftest import BUILD, ServerProcess
from d2delta.v1 import motion_service_pb2 as motion_pb2


class FakeDrives:
    def __init__(self):
        self.proc = subprocess.Popen(
            [str(BUILD / "bin" / "d2fakedrive"), "--port", "0", "--drives",
             "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.ports = []
        for _ in range(2):
            line = self.proc.stdout.readline()
            if "listening on" not in line:
                self.proc.kill()
                raise RuntimeError("d2fakedrive did not start: " + line +
                                   self.proc.stderr.read())
            self.ports.append(int(line.rsplit(":", 1)[1]))

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(timeout=5)


def _config(ports):
    fd, path = tempfile.mkstemp(suffix=".yaml", prefix="d2-modbus-")
    with os.fdopen(fd, "w") as f:
        f.write(f"""backend: modbus
motion:
  following_error_rad: 0.05
modbus:
  theta1: {{host: 127.0.0.1, port: {ports[0]}, unit_id: 1}}
  theta4: {{host: 127.0.0.1, port: {ports[1]}, unit_id: 1}}
  bus_cycle_hz: 250
  response_timeout: 0.1s
  stale_feedback: 0.3s
  watchdog: 0.2s
""")
    return path


@pytest.fixture
def rig():
    drives = FakeDrives()
    config = _config(drives.ports)
    server = ServerProcess("--config", config)
    yield drives, server, config
    if server.proc.poll() is None:
        server.stop()
    drives.kill()
    os.unlink(config)


def _wait_for(predicate, timeout_s=3.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def test_the_circle_on_fake_drives_follows_the_plan(rig):
    import d2delta
    _, server, _ = rig
    with d2delta.connect(server.target) as robot:
        assert robot.info().backend == "modbus"
        with robot.lease("pytest-modbus"):
            robot.enable()
            bus = robot.state().bus
            assert bus.cycles > 0 and len(bus.drive_error_codes) == 2
            robot.move_line(20.0, -155.0, tool_speed_mm_per_s=50.0)
            status = robot.move_circle((0.0, -155.0), 20.0, turns=1.0,
                                       tool_speed_mm_per_s=60.0)
            assert status.outcome == motion_pb2.MOTION_OUTCOME_SUCCEEDED
            record = robot.record(status.motion_id)
    worst = 0.0
    for s in record.samples:
        p, m = s.planned_tool.position, s.measured_tool.position
        worst = max(worst, ((p.x_mm - m.x_mm) ** 2 +
                            (p.y_mm - m.y_mm) ** 2) ** 0.5)
        # On the circle, within the drives' lag (30 Hz servo, 250 Hz bus).
        r = ((m.x_mm ** 2) + (m.y_mm + 155.0) ** 2) ** 0.5
        assert abs(r - 20.0) < 1.0
    assert len(record.samples) > 500
    print(f"worst tracking {worst:.3f} mm")
    assert worst < 2.0, worst


def test_a_dead_drive_is_a_fault_and_a_dead_server_trips_the_watchdog(rig):
    import d2delta
    drives, server, config = rig
    with d2delta.connect(server.target) as robot:
        with robot.lease("pytest-modbus"):
            robot.enable()
            robot.move_line(30.0, -150.0, tool_speed_mm_per_s=20.0,
                            wait=False)
            time.sleep(0.2)
            # The server dies while the robot moves: the drives stop on their
            # own watchdog (0.2 s) with nobody telling them.
            server.proc.send_signal(signal.SIGKILL)
            server.proc.wait(timeout=5)
    time.sleep(0.5)
    again = ServerProcess("--config", config)
    try:
        with d2delta.connect(again.target) as robot:
            assert _wait_for(
                lambda: robot.state().controller_state ==
                motion_pb2.CONTROLLER_STATE_FAULT)
            state = robot.state()
            assert "drive" in state.fault_word_text
            # The drives' watchdog fault (CiA 402 error code 0x8130).
            assert list(state.bus.drive_error_codes) == [0x8130, 0x8130]
            # A dead drive process: stale feedback is a fault, never old
            # data presented as new.
            drives.kill()
            with pytest.raises(d2delta.D2DeltaError):
                with robot.lease("pytest-modbus"):
                    robot.reset_faults()
                    robot.enable()
    finally:
        if again.proc.poll() is None:
            again.stop()
