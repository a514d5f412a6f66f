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
    """One d2fakedrive process with `drives` drives on port, port + 1, ...
    (port 0: any free ports, one each, not necessarily consecutive)."""

    def __init__(self, drives=2, port=0, initial_position_counts=()):
        args = [str(BUILD / "bin" / "d2fakedrive"), "--port", str(port),
                "--drives", str(drives)]
        if initial_position_counts:
            args += ["--initial-position-counts",
                     *(str(c) for c in initial_position_counts)]
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True)
        self.ports = []
        for _ in range(drives):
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


def test_the_circle_on_fake_drives_follows_the_plan(rig, record_property):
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
    t = d2delta.tracking(record)
    worst_radial_mm = 0.0
    for s, on_time in zip(record.samples, t.on_time):
        m = s.measured_tool.position
        r = ((m.x_mm ** 2) + (m.y_mm + 155.0) ** 2) ** 0.5
        # On the circle, within the drives' lag (30 Hz servo, 250 Hz bus):
        # lagging along the path keeps a point on the circle. Not after a
        # late cycle (d2delta.tracking): a stalled machine reads the two
        # drives at different moments, so their pair is off the path.
        if on_time:
            assert abs(r - 20.0) < 1.0, (s.time_s, r)
        worst_radial_mm = max(worst_radial_mm, abs(r - 20.0))
    assert len(t.errors_mm) > 500
    assert t.on_time_samples > 0.25 * t.samples
    errors_mm = sorted(t.errors_mm)
    p95, worst = errors_mm[int(0.95 * len(errors_mm))], errors_mm[-1]
    print(f"tracking p95 {p95:.3f} mm, worst {worst:.3f} mm, "
          f"worst off the circle {worst_radial_mm:.3f} mm")
    record_property("p95_tracking_error_mm", p95)
    record_property("max_tracking_error_mm", worst)
    record_property("max_radial_error_mm", worst_radial_mm)
    # Behind the plan by the drives' lag: about 0.3 mm at 60 mm/s (p95 0.4 to
    # 0.6 mm measured, idle or with every core busy). The worst sample is
    # bounded loosely: the fake drives are an ordinary process, and a VM's
    # stall of a few tens of ms puts one sample 2 mm behind (seen in CI),
    # without anything being wrong with the path.
    assert p95 < 1.0, p95
    assert worst < 4.0, worst
    assert worst_radial_mm < 4.0, worst_radial_mm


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


# Encoder counts of the fake drives per joint radian (counts_per_revolution
# 131072, gear 1, zero 0: the config's defaults).
_COUNTS_PER_RAD = 131072 / (2 * 3.141592653589793)


@pytest.fixture
def split_rig():
    """As `rig`, but one d2fakedrive process per drive, so that one drive
    can die and a new one come back on its port. drives[i] may be replaced
    by the test; whatever is in the list at the end is killed."""
    drives = [FakeDrives(drives=1), FakeDrives(drives=1)]
    config = _config([d.ports[0] for d in drives])
    server = ServerProcess("--config", config)
    yield drives, server
    if server.proc.poll() is None:
        server.stop()
    for d in drives:
        d.kill()
    os.unlink(config)


def _connections_to(port):
    """Established TCP connections accepted on 127.0.0.1:`port` (Linux
    /proc/net/tcp): the drive's own view of who is connected to it."""
    count = 0
    with open("/proc/net/tcp", encoding="ascii") as f:
        next(f)
        for line in f:
            fields = line.split()
            local_port = int(fields[1].rsplit(":", 1)[1], 16)
            if local_port == port and fields[3] == "01":  # ESTABLISHED
                count += 1
    return count


def test_a_dropped_drive_reconnects_only_disabled_after_reset(split_rig):
    """docs/backends.md, Reconnect: a dropped TCP connection is a fault; the
    backend reconnects only after ResetFaults, with the drives disabled, and
    re-enabling is an explicit Enable. Truth: the drive processes (which one
    died, on which port the new one listens, where it starts) and the
    commanded joint target."""
    import d2delta
    drives, server = split_rig
    theta4_port = drives[1].ports[0]
    with d2delta.connect(server.target) as robot, \
            robot.lease("pytest-modbus"):
        robot.enable()
        before = robot.state().bus
        assert before.reconnects == 0 and before.last_error == ""
        # A slow joint move (about 2 s); theta4's drive dies under it.
        moving = robot.move_joints(0.3, -0.3, wait=False,
                                   joint_velocity_rad_per_s=0.15)
        time.sleep(0.3)
        drives[1].kill()

        # A fault at once (the peer reset the connection), blaming theta4's
        # link only: theta1 was quick-stopped by the backend, not faulted.
        assert _wait_for(lambda: robot.state().controller_state ==
                         motion_pb2.CONTROLLER_STATE_FAULT)
        ended = robot.wait(moving.motion_id, timeout_s=10, check=False)
        assert ended.outcome == motion_pb2.MOTION_OUTCOME_ABORTED, ended
        assert "communication timeout" in ended.end_reason
        state = robot.state()
        assert not state.enabled
        assert state.fault == "feedback lost"
        assert state.fault_word_text == "communication timeout"
        # The measured joints are the last good ones, and say so.
        assert not state.feedback_valid
        assert state.measured_time.ToNanoseconds() < \
            state.time.ToNanoseconds()
        errors = (state.bus.timeouts + state.bus.exceptions +
                  state.bus.crc_errors + state.bus.other_errors)
        before_errors = (before.timeouts + before.exceptions +
                         before.crc_errors + before.other_errors)
        assert errors > before_errors
        assert state.bus.last_error.startswith("theta4 "), state.bus.last_error
        assert state.bus.reconnects == 0
        died_theta4 = state.measured_joints.theta4_rad

        # While theta4 is still dead a reset cannot reconnect: it fails and
        # says why; the robot stays in FAULT.
        with pytest.raises(d2delta.D2DeltaError) as refused:
            robot.reset_faults()
        assert refused.value.code.name == "FAILED_PRECONDITION"
        assert refused.value.reason is d2delta.ErrorReason.FAULT_PERSISTS
        assert "theta4" in refused.value.message
        assert "cannot reconnect" in refused.value.message
        state = robot.state()
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_FAULT
        assert state.bus.reconnects == 0
        assert "cannot reconnect" in state.bus.last_error

        # A new theta4 drive on the same port, somewhere else than where the
        # old one died (as if the arm had been moved by hand meanwhile).
        restart_rad = 0.05
        assert abs(died_theta4 - restart_rad) > 0.05, died_theta4
        restart_counts = round(restart_rad * _COUNTS_PER_RAD)
        drives[1] = FakeDrives(drives=1, port=theta4_port,
                               initial_position_counts=[restart_counts])
        assert drives[1].ports == [theta4_port]
        # (1) No reset, no reconnect: the backend leaves the link closed (the
        # new drive sees nobody connect), the robot stays in FAULT and
        # Enable is refused.
        time.sleep(0.5)
        assert _connections_to(theta4_port) == 0
        state = robot.state()
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_FAULT
        assert state.bus.reconnects == 0
        with pytest.raises(d2delta.D2DeltaError) as refused:
            robot.enable()
        assert refused.value.code.name == "FAILED_PRECONDITION"
        assert refused.value.reason is d2delta.ErrorReason.CONTROLLER_FAULT
        assert "reset faults first" in refused.value.message
        assert robot.state().controller_state == \
            motion_pb2.CONTROLLER_STATE_FAULT

        # (2) ResetFaults reconnects (retried briefly in case the new drive
        # is slow to answer on a loaded machine): DISABLED, not enabled, one
        # reconnect (theta4's link; theta1's stayed up), fresh feedback from
        # the new drive.
        end = time.monotonic() + 5.0
        while True:
            try:
                state = robot.reset_faults()
                break
            except d2delta.D2DeltaError as error:
                if time.monotonic() > end:
                    raise
                print(f"reset retried: {error}")
                time.sleep(0.2)
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_DISABLED
        assert not state.enabled
        assert state.fault_word == 0 and state.fault == ""
        assert state.feedback_valid
        assert state.bus.reconnects == 1
        assert _connections_to(theta4_port) == 1
        assert list(state.bus.drive_error_codes) == [0, 0]
        # The new drive's position (quantised to a count), not the old one.
        restart_measured = restart_counts / _COUNTS_PER_RAD
        assert _wait_for(lambda: abs(
            robot.state().measured_joints.theta4_rad - restart_measured) <
            1.5 / _COUNTS_PER_RAD)
        # Still disabled a while later: nothing enables by itself.
        time.sleep(0.3)
        state = robot.state()
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_DISABLED
        assert not state.enabled
        held = state.measured_joints

        # (3) An explicit Enable works, bumpless at the new position (a hold
        # at the old one would jump theta4 by more than 0.05 rad), and a move
        # reaches its target on the new connection.
        state = robot.enable()
        assert state.enabled
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_IDLE
        time.sleep(0.2)
        state = robot.state()
        assert abs(state.measured_joints.theta1_rad - held.theta1_rad) < 1e-3
        assert abs(state.measured_joints.theta4_rad - held.theta4_rad) < 1e-3
        target = (0.1, -0.1)
        done = robot.move_joints(*target, joint_velocity_rad_per_s=0.5)
        assert done.outcome == motion_pb2.MOTION_OUTCOME_SUCCEEDED
        # The fake servo (30 Hz, damping 0.9: time constant ~6 ms; a
        # transient of ~2 counts past the target at the move's end) settles
        # on the commanded count within ~0.1 s: the target to within its
        # quantisation (half a count), plus margin.
        tolerance = 1.0 / _COUNTS_PER_RAD

        def at_target():
            m = robot.state().measured_joints
            return (abs(m.theta1_rad - target[0]) < tolerance and
                    abs(m.theta4_rad - target[1]) < tolerance)

        assert _wait_for(at_target, timeout_s=3.0), robot.state()
        time.sleep(0.2)
        assert at_target(), robot.state()  # settled, not passing through
        state = robot.state()
        assert state.controller_state == motion_pb2.CONTROLLER_STATE_IDLE
        assert state.bus.reconnects == 1
        print(f"settled at {state.measured_joints.theta1_rad:.6f} "
              f"{state.measured_joints.theta4_rad:.6f}; "
              f"bus errors {state.bus.other_errors}")


def test_debug_service_on_a_backend_without_faults(tmp_path):
    """DebugService turned on by hand for a backend that cannot inject
    faults: it answers NOT_SUPPORTED, never a fault it did not make."""
    import d2delta
    drives = FakeDrives()
    path = _config(drives.ports)
    with open(path, "a") as f:
        f.write("motion:\n  debug_service: true\n")
    server = None
    try:
        server = ServerProcess("--config", path)
        with d2delta.connect(server.target) as robot:
            with pytest.raises(d2delta.D2DeltaError) as refused:
                robot.inject_fault("drive_theta1")
            assert refused.value.code.name == "FAILED_PRECONDITION"
            assert refused.value.reason is d2delta.ErrorReason.NOT_SUPPORTED
            assert "modbus" in refused.value.message
    finally:
        if server is not None and server.proc.poll() is None:
            server.stop()
        drives.kill()
        os.unlink(path)


def test_the_shipped_modbus_fake_config_runs(tmp_path):
    """deploy/modbus-fake.yaml as shipped (only its drive ports moved to
    free ones): it starts, the emergency-stop input it configures reads as
    released on the fake, and a move reaches its target."""
    import d2delta
    from conftest import ROOT
    text = (ROOT / "deploy" / "modbus-fake.yaml").read_text()
    assert "port: 5020" in text and "port: 5021" in text
    drives = [FakeDrives(drives=1), FakeDrives(drives=1)]
    config = tmp_path / "modbus-fake.yaml"
    config.write_text(text.replace("port: 5020", f"port: {drives[0].ports[0]}")
                      .replace("port: 5021", f"port: {drives[1].ports[0]}"))
    server = ServerProcess("--config", str(config))
    try:
        with d2delta.connect(server.target) as robot, \
                robot.lease("pytest-modbus"):
            state = robot.enable()
            assert state.enabled and state.fault_word == 0, state
            done = robot.move_joints(0.05, -0.05, joint_velocity_rad_per_s=0.5)
            assert done.outcome == motion_pb2.MOTION_OUTCOME_SUCCEEDED
            assert _wait_for(lambda: abs(
                robot.state().measured_joints.theta1_rad - 0.05) <
                1.0 / _COUNTS_PER_RAD, timeout_s=3.0), robot.state()
    finally:
        if server.proc.poll() is None:
            server.stop()
        for d in drives:
            d.kill()
