"""Error reasons as an API (docs/api.md "Errors"): every failure path the
real server can be driven into from outside, each checked for its gRPC code,
its d2delta.v1.ErrorReason and the metadata facts (holder, motion_id, value,
limit, field); then a walk over the enum: each value is produced here or by
the named C++ test that reaches it (paths a client cannot drive on the
simulator, e.g. a controller that does not reach IDLE in time)."""

import math
import pathlib
import threading
import time
import uuid

import grpc
import pytest

from conftest import ServerProcess

import d2delta
from d2delta import ErrorReason as R
from d2delta.v1 import error_reason_pb2
from d2delta.v1 import motion_service_pb2 as m
from d2delta.v1 import motion_service_pb2_grpc as mg
from d2delta.v1 import kinematics_service_pb2 as k
from d2delta.v1 import kinematics_service_pb2_grpc as kg

ROOT = pathlib.Path(__file__).resolve().parents[2]

# Reasons no client can drive the simulator server into on purpose, and the
# test (file, name) that produces and checks each one. The walk checks that
# the test still exists, so this list cannot rot silently.
ELSEWHERE = {
    "CONTROLLER_STOPPING": ("tests/core/controller_test.cc",
                            "EnableWhileStoppingSaysSo"),
    "NOT_REFERENCED": ("tests/runtime/motion_runtime_test.cc",
                       "WithoutAReferenceMotionAndJogsAreRefused"),
    "STATE_CHANGE_TIMEOUT": ("tests/runtime/motion_runtime_test.cc",
                             "AnEnableTheLoopDoesNotTakeInTimeSaysSo"),
    "SHUTTING_DOWN": ("tests/runtime/motion_runtime_test.cc",
                      "ShutdownAnswersEveryWaitingCall"),
    # A client that cancelled never reads the answer: the trail does.
    "CALLER_CANCELLED": ("tests/runtime/motion_runtime_test.cc",
                         "ACancelledWaitIsAnsweredAndStartsNothing"),
    "RESOURCE_LIMIT": ("tests/runtime/calibration_jobs_test.cc",
                       "JobsRunInOrderAndTheQueueIsBounded"),
    "BACKEND_REFUSED": ("tests/modbus/modbus_backend_test.cc",
                        "FailedHomingFailsEnable"),
    "NOT_SUPPORTED": ("tests/python/test_modbus_fake.py",
                      "test_debug_service_on_a_backend_without_faults"),
    # The paper's distal links are long enough to close the loop at any
    # joint angles; a geometry with short ones is the core's test.
    "DOES_NOT_ASSEMBLE": ("tests/core/kinematics_test.cc",
                          "UnassemblableInputSaysByHowMuch"),
    # Points the default margins and modes keep out of reach of a client.
    "ASSEMBLY_MODE": ("tests/core/kinematics_test.cc",
                      "WrongAssemblyModeIsRefused"),
    "SINGULARITY": ("tests/core/trajectory_test.cc",
                    "PathsIntoASingularityMarginAreRejected"),
    # A bug's reason: any status the server did not expect to make.
    "INTERNAL_ERROR": ("tests/server/status_mapping_test.cc",
                       "EveryCodeGetsAnApiReasonNeverItsOwnName"),
}


class Walk:
    """Collects the reasons seen; `expect` checks one failure."""

    def __init__(self):
        self.seen = set()

    def expect(self, code, reason, call, **facts):
        with pytest.raises(d2delta.D2DeltaError) as e:
            call()
        err = e.value
        assert err.code == code, (reason, err)
        assert err.reason is reason, (reason, err, err.metadata)
        for key, value in facts.items():
            assert err.metadata.get(key) == value, (reason, key, err.metadata)
        self.seen.add(reason.value)
        return err


def _raw_error(future_or_call):
    """The D2DeltaError of a finished raw stub call that failed."""
    try:
        future_or_call()
    except grpc.RpcError as error:
        raise d2delta.D2DeltaError.from_rpc_error(error) from None
    raise AssertionError("the call succeeded")


@pytest.fixture(scope="module")
def walk():
    return Walk()


@pytest.fixture(scope="module")
def tight_server(tmp_path_factory):
    """The default simulator with small limits the walk can reach: two
    streams per client, WaitMotion gives up after 0.3 s without a deadline,
    and a short-lived lease."""
    d = tmp_path_factory.mktemp("reasons")
    config = d / "d2deltad.yaml"
    config.write_text("limits:\n  max_streams_per_client: 2\n"
                      "  default_wait_timeout: 0.3s\n")
    s = ServerProcess("--config", str(config))
    yield s
    if s.proc.poll() is None:
        s.stop()


def test_request_and_kinematics_reasons(tight_server, walk):
    with d2delta.connect(tight_server.target) as robot:
        walk.expect(grpc.StatusCode.INVALID_ARGUMENT, R.NOT_FINITE,
                    lambda: robot.fk(math.nan, 0.0),
                    field="joints.theta1_rad")
        walk.expect(grpc.StatusCode.OUT_OF_RANGE, R.BEYOND_REACH,
                    lambda: robot.ik(1000.0, 0.0))
        # PlanMotion names the fields by its oneof (linear, arc, joints),
        # the moves by "move".
        e = walk.expect(grpc.StatusCode.INVALID_ARGUMENT, R.INVALID_VALUE,
                        lambda: robot.plan(line=(math.inf, -150)),
                        field="linear.target.x_mm")
        assert e.message.startswith("linear.target.x_mm = inf")
        walk.expect(grpc.StatusCode.OUT_OF_RANGE, R.JOINT_LIMIT,
                    lambda: robot.plan(joints=(10.0, 0.0)),
                    field="joints.target.theta1_rad")
        walk.expect(grpc.StatusCode.OUT_OF_RANGE, R.JOINT_LIMIT,
                    lambda: robot.plan(line=(0, -400)), field="linear.path")
        with robot.lease("reasons"):
            robot.enable()
            e = walk.expect(grpc.StatusCode.OUT_OF_RANGE, R.LIMIT_EXCEEDED,
                            lambda: robot.move_line(
                                10, -150, tool_speed_mm_per_s=1e6),
                            field="limits.tool_speed_mm_per_s",
                            value="1e+06")
            assert float(e.metadata["limit"]) > 0
            e = walk.expect(grpc.StatusCode.OUT_OF_RANGE, R.JOINT_LIMIT,
                            lambda: robot.move_joints(10.0, 0.0),
                            field="move.target.theta1_rad", value="10")
            assert float(e.metadata["limit"]) < 10


def test_lease_reasons(tight_server, walk):
    with d2delta.connect(tight_server.target) as a, \
            d2delta.connect(tight_server.target) as b:
        walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.LEASE_REQUIRED,
                    a.enable, field="lease_id")
        walk.expect(grpc.StatusCode.INVALID_ARGUMENT, R.INVALID_VALUE,
                    lambda: a.lease(""), field="holder")
        with a.lease("alice"):
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.LEASE_HELD,
                        lambda: b.lease("bob"), holder="alice")
            b._lease_id = "forged"
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.LEASE_HELD,
                        b.enable, holder="alice")
        # A lease that is not renewed lapses; its id then says so.
        stub = mg.MotionServiceStub(a._channel)
        lease = stub.AcquireLease(m.AcquireLeaseRequest(
            holder="carol", ttl={"nanos": 100_000_000}), timeout=5).lease
        time.sleep(0.3)
        b._lease_id = lease.lease_id
        walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.LEASE_EXPIRED,
                    b.enable, holder="carol")
        b._lease_id = ""
        # Taken over: the old id names who took it.
        with a.lease("dave") as old:
            with b.take_over_lease("erin"):
                a._lease_id = old.lease_id
                walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                            R.LEASE_TAKEN, a.enable, holder="erin")


def test_controller_and_motion_reasons(tight_server, walk):
    with d2delta.connect(tight_server.target) as robot:
        with robot.lease("reasons-motion"):
            robot.disable()
            deadline = time.monotonic() + 5
            while robot.state().controller_state != m.CONTROLLER_STATE_DISABLED:
                assert time.monotonic() < deadline
                time.sleep(0.01)
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.NOT_ENABLED,
                        lambda: robot.move_line(10, -150), state="DISABLED")
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.NO_FAULT,
                        robot.reset_faults, state="DISABLED")
            robot.enable()
            robot.move_line(0, -150)
            first = robot.move_line(30, -150, tool_speed_mm_per_s=20,
                                    wait=False)
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                        R.MOTION_RUNNING, lambda: robot.move_line(-30, -150),
                        motion_id=str(first.motion_id))
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                        R.CHANGE_UNDER_MOTION,
                        lambda: robot.set_tool_offset(1.0, 0.0))
            # No client deadline: the server's 0.3 s default ends the wait.
            stub = mg.MotionServiceStub(robot._channel)
            walk.expect(grpc.StatusCode.DEADLINE_EXCEEDED, R.DEADLINE_PASSED,
                        lambda: _raw_error(lambda: stub.WaitMotion(
                            m.WaitMotionRequest(motion_id=first.motion_id))),
                        motion_id=str(first.motion_id))
            robot.stop()
            robot.wait(first.motion_id, check=False)
            # Request ids: a retry while the first call still waits (a
            # preempting start waits for the slow motion to brake, 1.5 s),
            # then the same id with another request.
            robot.move_line(-50, -150)
            robot.move_line(50, -150, tool_speed_mm_per_s=40,
                            tool_acceleration_mm_per_s2=20, wait=False)
            time.sleep(1.5)
            rid = str(uuid.uuid4())
            preempting = m.MoveLinearRequest(
                lease_id=robot._lease_id, request_id=rid, preempt=True,
                move=m.LinearMove(target={"x_mm": 0, "y_mm": -150}))
            waiting = stub.MoveLinear.future(preempting, timeout=20)
            time.sleep(0.3)
            walk.expect(grpc.StatusCode.ABORTED, R.REQUEST_IN_PROGRESS,
                        lambda: robot._call(stub.MoveLinear, preempting),
                        field="request_id", value=rid)
            started = waiting.result()
            walk.expect(grpc.StatusCode.INVALID_ARGUMENT, R.REQUEST_ID_REUSED,
                        lambda: robot.move_line(5, -150, request_id=rid),
                        field="request_id")
            robot.wait(started.motion.motion_id)
            # An arc "as specified" that does not start where the tool is.
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                        R.NOT_AT_PATH_START,
                        lambda: robot.move_arc((0, -150), turns=1,
                                               radius_mm=5.0),
                        field="move.radius_mm")
            walk.expect(grpc.StatusCode.NOT_FOUND, R.UNKNOWN_ID,
                        lambda: robot.motion(987654321),
                        field="motion_id", value="987654321")
            robot.teach("reasons-home")
            walk.expect(grpc.StatusCode.ALREADY_EXISTS, R.NAME_TAKEN,
                        lambda: robot.teach("reasons-home"))
            walk.expect(grpc.StatusCode.NOT_FOUND, R.UNKNOWN_NAME,
                        lambda: robot.move_joints(point="no-such-point"),
                        value="no-such-point")
            # Faults: a drive fault, then an encoder that stays lost, then
            # the emergency stop.
            robot.inject_fault("drive_theta1")
            time.sleep(0.05)
            e = walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                            R.CONTROLLER_FAULT, robot.enable,
                            fault="backend fault")
            assert int(e.metadata["fault_word"]) != 0
            robot.inject_fault("drive_theta1", clear=True)
            robot.reset_faults()
            robot.inject_fault("encoder_dropout")
            time.sleep(0.05)
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.FAULT_PERSISTS,
                        robot.reset_faults)
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION, R.FEEDBACK_LOST,
                        lambda: robot.teach("reasons-blind"))
            robot.inject_fault("encoder_dropout", clear=True)
            robot.reset_faults()
            robot.inject_fault("emergency_stop")
            time.sleep(0.05)
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                        R.EMERGENCY_STOP_ACTIVE, robot.reset_faults)
            robot.inject_fault("emergency_stop", clear=True)
            robot.reset_faults()


def test_jog_and_stream_reasons(tight_server, walk):
    with d2delta.connect(tight_server.target) as robot:
        with robot.lease("reasons-jog"):
            robot.enable()
            with robot.jog("joint", fractions=(0.05, 0.0)):
                time.sleep(0.1)
                snapshot = robot.state()
                assert snapshot.active_jog_id != 0
                walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                            R.JOG_RUNNING, lambda: robot.move_line(0, -150),
                            jog_id=str(snapshot.active_jog_id))
            stub = mg.MotionServiceStub(robot._channel)

            def first_then(pause_s, then_stop=False):
                def requests():
                    yield m.JogRequest(lease_id=robot._lease_id,
                                       mode=m.JOG_MODE_JOINT,
                                       axis1_fraction=0.05)
                    deadline = time.monotonic() + pause_s
                    while time.monotonic() < deadline:
                        if then_stop:
                            yield m.JogRequest(axis1_fraction=0.05)
                        time.sleep(0.05)
                return stub.Jog.future(requests(), timeout=10)

            # The deadman: the client stops sending.
            jog = first_then(1.5)
            walk.expect(grpc.StatusCode.ABORTED, R.DEADMAN_TIMEOUT,
                        lambda: _raw_error(jog.result))
            # A stop ends a jog that keeps sending.
            jog = first_then(3.0, then_stop=True)
            time.sleep(0.3)
            robot.stop()
            walk.expect(grpc.StatusCode.ABORTED, R.INTERRUPTED,
                        lambda: _raw_error(jog.result))
        # Two streams per client: the third is refused, naming the limit.
        a = robot.watch(interval_s=0.05)
        b = robot.watch(interval_s=0.05)
        next(a), next(b)
        walk.expect(grpc.StatusCode.RESOURCE_EXHAUSTED, R.TOO_MANY_STREAMS,
                    lambda: next(robot.watch(interval_s=0.05)), limit="2")
        a.close(), b.close()


def test_calibration_reasons(tight_server, walk):
    from d2delta.v1 import calibration_service_pb2 as c
    from d2delta.v1 import types_pb2 as types
    with d2delta.connect(tight_server.target) as robot:
        theta1 = robot.state().measured_joints.theta1_rad
        with robot.lease("reasons-cal"):
            request = c.ApplyCalibrationRequest(
                lease_id=robot._lease_id, source="limits below the robot",
                geometry=types.Geometry(limits=types.JointLimits(
                    theta1_min_rad=-1.5, theta1_max_rad=theta1 - 0.1)))
            walk.expect(grpc.StatusCode.FAILED_PRECONDITION,
                        R.CALIBRATION_NOT_APPLICABLE,
                        lambda: robot._call(robot._calibration.ApplyCalibration,
                                            request))
            # Distal links too short to meet anywhere.
            walk.expect(grpc.StatusCode.INVALID_ARGUMENT, R.INVALID_GEOMETRY,
                        lambda: robot.apply_calibration(
                            {"l2_mm": 1.0, "l3_mm": 1.0}))


def test_access_reasons(tmp_path, walk):
    import hashlib
    token = "tok-observer-reasons-0123456789"
    tokens = tmp_path / "tokens.yaml"
    tokens.write_text(
        "tokens:\n  - name: watcher\n    role: observer\n"
        f"    sha256: {hashlib.sha256(token.encode()).hexdigest()}\n")
    config = tmp_path / "d2deltad.yaml"
    config.write_text(f"auth:\n  tokens_file: {tokens}\n")
    s = ServerProcess("--config", str(config))
    try:
        with d2delta.connect(s.target) as anonymous:
            walk.expect(grpc.StatusCode.UNAUTHENTICATED, R.TOKEN_MISSING,
                        lambda: anonymous.fk(0.2, -0.1))
        with d2delta.connect(s.target, token="not-a-token") as stranger:
            walk.expect(grpc.StatusCode.UNAUTHENTICATED, R.TOKEN_INVALID,
                        lambda: stranger.fk(0.2, -0.1))
        with d2delta.connect(s.target, token=token) as watcher:
            walk.expect(grpc.StatusCode.PERMISSION_DENIED,
                        R.ROLE_INSUFFICIENT, lambda: watcher.lease("w"),
                        role="observer", required_role="operator")
    finally:
        s.stop()


def test_every_reason_is_produced_somewhere(walk):
    """Runs last (file order): what the tests above saw, plus the reasons
    produced by the named C++ and Modbus tests, is the whole enum."""
    names = {v.name[len("ERROR_REASON_"):]
             for v in error_reason_pb2.ErrorReason.DESCRIPTOR.values
             if v.number != 0}
    assert {r.value for r in R} - {"UNSPECIFIED"} == names
    for reason, (path, test) in ELSEWHERE.items():
        assert reason in names, reason
        source = (ROOT / path).read_text()
        assert test in source, (reason, path, test)
        constant = "kReason" + "".join(w.capitalize()
                                       for w in reason.split("_"))
        assert reason in source or constant in source, \
            (reason, path, "does not check it")
    missing = names - walk.seen - set(ELSEWHERE)
    assert not missing, f"never produced: {sorted(missing)}"
    assert not walk.seen & set(ELSEWHERE), "listed as elsewhere but seen"
