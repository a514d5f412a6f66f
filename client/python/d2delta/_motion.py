"""Motion calls of the Python client (mixed into Robot).

    with robot.lease("my-script"):          # heartbeat runs in the background
        robot.enable()
        robot.move_line(20, -155)            # waits until the motion ends
        m = robot.move_circle((0, -155), radius_mm=20, start_angle_rad=0,
                              turns=2, tool_speed_mm_per_s=100)
        robot.record_csv(m.motion_id, "circle.csv")

Moves wait for their end by default (wait=False returns once started) and
raise D2DeltaError when the motion does not succeed (code ABORTED with the
outcome in the message), so a script stops at the first surprise.

Cartesian targets (move_line, move_arc/move_circle, move_path, plan) are
tool centre point (TCP) positions, mm: point o plus the tool offset
(set_tool_offset), in the work frame `frame` (set_frame; None: the robot
frame). With no tool offset and no frame that is point o in the robot frame,
as before. move_joints(point=...) and move_line(point=...) go to a taught
point (teach): its joints, or the point o of that pose along a line.
"""

import csv
import threading
import time

import grpc
from google.protobuf import duration_pb2

from d2delta.v1 import debug_service_pb2 as _d
from d2delta.v1 import debug_service_pb2_grpc as _dg
from d2delta.v1 import motion_service_pb2 as _m
from d2delta.v1 import motion_service_pb2_grpc as _mg
from d2delta.v1 import types_pb2 as types

_LIMIT_FIELDS = ("tool_speed_mm_per_s", "tool_acceleration_mm_per_s2",
                 "tool_jerk_mm_per_s3", "joint_velocity_rad_per_s",
                 "joint_acceleration_rad_per_s2", "joint_jerk_rad_per_s3")

_FAULTS = {
    "drive_theta1": _d.SIMULATED_FAULT_DRIVE_THETA1,
    "drive_theta4": _d.SIMULATED_FAULT_DRIVE_THETA4,
    "encoder_dropout": _d.SIMULATED_FAULT_ENCODER_DROPOUT,
    "comm_timeout": _d.SIMULATED_FAULT_COMM_TIMEOUT,
    "emergency_stop": _d.SIMULATED_FAULT_EMERGENCY_STOP,
}

#: Columns of the execution-record CSV (same as `d2ctl record --csv`).
RECORD_CSV_COLUMNS = (
    "time_s", "braking",
    "planned_x_mm", "planned_y_mm", "planned_vx_mm_per_s", "planned_vy_mm_per_s",
    "planned_ax_mm_per_s2", "planned_ay_mm_per_s2",
    "measured_x_mm", "measured_y_mm", "measured_vx_mm_per_s",
    "measured_vy_mm_per_s", "measured_ax_mm_per_s2", "measured_ay_mm_per_s2",
    "commanded_theta1_rad", "commanded_theta4_rad",
    "measured_theta1_rad", "measured_theta4_rad")


def _stop_category(category):
    """IEC 60204-1 category 0, 1 or 2 -> the StopCategory named by what it
    does (the enum's wire numbers are not the category numbers)."""
    return {0: _m.STOP_CATEGORY_IMMEDIATE_POWER_OFF,
            1: _m.STOP_CATEGORY_CONTROLLED_POWER_OFF,
            2: _m.STOP_CATEGORY_CONTROLLED_HOLD}[category]


def _duration(seconds):
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(round(seconds * 1e9)))
    return d


def _point(p):
    return types.ToolPoint(x_mm=p[0], y_mm=p[1])


def _joint_move(theta1_rad, theta4_rad, point):
    """A JointMove to the joints or the taught point (both given: both are
    sent, and the server refuses them)."""
    move = _m.JointMove(taught_point=point or "")
    if theta1_rad is not None or theta4_rad is not None or point is None:
        if theta1_rad is None or theta4_rad is None:
            raise TypeError("give theta1_rad and theta4_rad, or point=")
        move.target.CopyFrom(types.JointAngles(theta1_rad=theta1_rad,
                                               theta4_rad=theta4_rad))
    return move


def _linear_move(x_mm, y_mm, frame, point):
    """A LinearMove to the TCP target in `frame` or to the taught point."""
    move = _m.LinearMove(taught_point=point or "", frame=frame or "")
    if x_mm is not None or y_mm is not None or point is None:
        if x_mm is None or y_mm is None:
            raise TypeError("give x_mm and y_mm, or point=")
        move.target.CopyFrom(types.ToolPoint(x_mm=x_mm, y_mm=y_mm))
    return move


def _events(events):
    """OutputEvent messages from (output, value, at) tuples: `at` is an
    arc length in mm (float) or ("waypoint", i)."""
    out = []
    for output, value, at in events or ():
        e = _m.OutputEvent(output=output, value=value)
        if isinstance(at, tuple) and len(at) == 2 and at[0] == "waypoint":
            e.waypoint = at[1]
        else:
            e.arc_length_mm = float(at)
        out.append(e)
    return out


def _limits(kwargs):
    unknown = set(kwargs) - set(_LIMIT_FIELDS)
    if unknown:
        raise TypeError(f"unknown limit(s): {sorted(unknown)}; "
                        f"known: {_LIMIT_FIELDS}")
    return _m.MotionLimits(**kwargs)


class Lease:
    """The motion lease, kept alive by a heartbeat thread. A context manager:
    leaving the block releases it (which stops a running motion)."""

    def __init__(self, robot, holder, ttl_s, take_over=False):
        self._robot = robot
        self.previous_holder = ""
        if take_over:
            request = _m.TakeOverLeaseRequest(holder=holder)
            if ttl_s is not None:
                request.ttl.CopyFrom(_duration(ttl_s))
            answer = robot._call(robot._motion.TakeOverLease, request)
            self.previous_holder = answer.previous_holder
            self.info = answer.lease
        else:
            request = _m.AcquireLeaseRequest(holder=holder)
            if ttl_s is not None:
                request.ttl.CopyFrom(_duration(ttl_s))
            self.info = robot._call(robot._motion.AcquireLease, request).lease
        self.lease_id = self.info.lease_id
        self._ttl_s = self.info.ttl.ToNanoseconds() * 1e-9
        self._stop = threading.Event()
        self.error = None
        # Renewals that timed out or found the server unavailable and were
        # tried again (a stalled machine, a restarting proxy).
        self.renewal_retries = 0
        self._thread = threading.Thread(target=self._beat,
                                        args=(time.monotonic(),),
                                        daemon=True)
        self._thread.start()
        robot._lease_id = self.lease_id

    def _beat(self, renewed_at):
        """Renews every ttl/3. A renewal that times out or finds the server
        unavailable is tried again, each try with all the time the lease has
        left, until the lease would have lapsed (counted from when the last
        successful renewal was sent: never later than the server's own
        count): one slow call on a loaded machine must not lose the lease.
        Any other error (the lease is gone) ends the heartbeat at once."""
        period = self._ttl_s / 3.0
        while not self._stop.wait(period):
            sent = time.monotonic()
            while True:
                left = renewed_at + self._ttl_s - time.monotonic()
                try:
                    self._robot._motion.RenewLease(
                        _m.RenewLeaseRequest(lease_id=self.lease_id),
                        timeout=max(left, 0.05))
                    renewed_at = sent
                    break
                except grpc.RpcError as e:
                    retry = e.code() in (grpc.StatusCode.DEADLINE_EXCEEDED,
                                         grpc.StatusCode.UNAVAILABLE)
                    if not retry or self._stop.is_set() or \
                            time.monotonic() >= renewed_at + self._ttl_s:
                        self.error = e  # lapsed, or the server is gone
                        return
                    self.renewal_retries += 1
                    if self._stop.wait(0.01):
                        return
                sent = time.monotonic()

    def release(self):
        self._stop.set()
        self._thread.join()
        if self._robot._lease_id == self.lease_id:
            self._robot._lease_id = ""
        try:
            self._robot._motion.ReleaseLease(
                _m.ReleaseLeaseRequest(lease_id=self.lease_id), timeout=5)
        except grpc.RpcError:
            pass  # already lapsed

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


class MotionMixin:
    """Motion methods; expects self._call, self._motion, self._lease_id."""

    # --- lease and power ---------------------------------------------------
    def lease(self, holder, ttl_s=None):
        """Acquires the lease (use as a context manager)."""
        return Lease(self, holder, ttl_s)

    def take_over_lease(self, holder, ttl_s=None):
        """Takes the lease from its holder (admin role; audited): the old
        holder's motion stops and its next call raises LEASE_TAKEN. A Lease
        like lease()'s; its previous_holder says from whom."""
        return Lease(self, holder, ttl_s, take_over=True)

    def enable(self):
        """Powers the drives (bumpless); returns the RobotState."""
        return self._call(self._motion.Enable,
                          _m.EnableRequest(lease_id=self._lease_id)).state

    def disable(self):
        """Category 1 stop (no lease needed)."""
        self._call(self._motion.Disable, _m.DisableRequest())

    def reset_faults(self):
        return self._call(self._motion.ResetFaults,
                          _m.ResetFaultsRequest(lease_id=self._lease_id)).state

    # --- moves ---------------------------------------------------------------
    def _move(self, method, request_type, move, preempt, wait, limits):
        # request_id= (any move): a retry with the same id gets the first
        # call's motion and never moves again (docs/api.md "Retries").
        request_id = limits.pop("request_id", "")
        request = request_type(lease_id=self._lease_id, move=move,
                               limits=_limits(limits), preempt=preempt,
                               request_id=request_id)
        status = self._call(method, request).motion
        return self.wait(status.motion_id) if wait else status

    def move_joints(self, theta1_rad=None, theta4_rad=None, *, point=None,
                    preempt=False, wait=True, **limits):
        """Synchronised joint move to (theta1_rad, theta4_rad), rad, or to
        the taught point `point` (its joints)."""
        return self._move(self._motion.MoveJoints, _m.MoveJointsRequest,
                          _joint_move(theta1_rad, theta4_rad, point),
                          preempt, wait, limits)

    def move_line(self, x_mm=None, y_mm=None, *, frame=None, point=None,
                  events=None, preempt=False, wait=True, **limits):
        """Straight line of the tool to the TCP target (x_mm, y_mm) in work
        frame `frame` (None: the robot frame), or to the taught point
        `point` (the point o of its pose; `frame` must then be None).
        events: path-synchronised outputs [(output, value, arc_length_mm),
        ...]; the returned status's output_events say when each fired."""
        move = _linear_move(x_mm, y_mm, frame, point)
        move.events.extend(_events(events))
        return self._move(self._motion.MoveLinear, _m.MoveLinearRequest,
                          move, preempt, wait, limits)

    @staticmethod
    def _arc(center, sweep_rad, turns, radius_mm, start_angle_rad, frame=None):
        move = _m.ArcMove(center=_point(center), sweep_rad=sweep_rad or 0.0,
                          turns=turns or 0.0, frame=frame or "")
        if radius_mm is not None:
            move.radius_mm = radius_mm
        if start_angle_rad is not None:
            move.start_angle_rad = start_angle_rad
        return move

    def move_arc(self, center, sweep_rad=None, *, turns=None, radius_mm=None,
                 start_angle_rad=None, frame=None, events=None, preempt=False,
                 wait=True, **limits):
        """Arc of the TCP about `center` (x_mm, y_mm) from where it is, by
        sweep_rad (signed, counter-clockwise positive) or turns. `center`
        and start_angle_rad are in work frame `frame` (None: the robot
        frame; the angle from the frame's x axis)."""
        move = self._arc(center, sweep_rad, turns, radius_mm, start_angle_rad,
                         frame)
        move.events.extend(_events(events))
        return self._move(self._motion.MoveArc, _m.MoveArcRequest, move,
                          preempt, wait, limits)

    def move_circle(self, center, radius_mm, start_angle_rad=0.0, turns=1.0,
                    **kwargs):
        """A circle as specified (centre, radius mm, start angle rad, turns;
        frame= as in move_arc); the TCP must be at its start point."""
        return self.move_arc(center, turns=turns, radius_mm=radius_mm,
                             start_angle_rad=start_angle_rad, **kwargs)

    def move_path(self, waypoints, blend_mm=0.0, *, frame=None, events=None,
                  preempt=False, wait=True, **limits):
        """Straight lines of the TCP through `waypoints` [(x_mm, y_mm), ...]
        in work frame `frame` (None: the robot frame), inner corners rounded
        by blend_mm (0: sharp corners, where the motion stops). events:
        [(output, value, arc_length_mm or ("waypoint", i)), ...], set when
        the path passes there (docs/operating.md)."""
        move = _m.PathMove(waypoints=[_point(p) for p in waypoints],
                           blend_mm=blend_mm, frame=frame or "",
                           events=_events(events))
        return self._move(self._motion.MovePath, _m.MovePathRequest, move,
                          preempt, wait, limits)

    def plan(self, *, joints=None, line=None, arc=None, path=None, blend_mm=0.0,
             frame=None, start=None, sample_interval_s=0.01, **limits):
        """Dry run. Give one of joints=(t1, t4) or a taught point's name,
        line=(x, y) or a taught point's name, arc=dict(center=...,
        sweep_rad=... | turns=..., radius_mm=..., start_angle_rad=...),
        path=[(x, y), ...]. Cartesian targets are TCP positions in work
        frame `frame` (None: the robot frame)."""
        request = _m.PlanMotionRequest(limits=_limits(limits))
        request.sample_interval.CopyFrom(_duration(sample_interval_s))
        if joints is not None:
            if isinstance(joints, str):
                request.joints.CopyFrom(_joint_move(None, None, joints))
            else:
                request.joints.CopyFrom(_joint_move(*joints, None))
        elif line is not None:
            if isinstance(line, str):
                request.linear.CopyFrom(_linear_move(None, None, frame, line))
            else:
                request.linear.CopyFrom(_linear_move(*line, frame, None))
        elif arc is not None:
            request.arc.CopyFrom(self._arc(arc["center"], arc.get("sweep_rad"),
                                           arc.get("turns"), arc.get("radius_mm"),
                                           arc.get("start_angle_rad"), frame))
        elif path is not None:
            request.path.CopyFrom(_m.PathMove(
                waypoints=[_point(p) for p in path], blend_mm=blend_mm,
                frame=frame or ""))
        if start is not None:
            request.start.theta1_rad, request.start.theta4_rad = start
        return self._call(self._motion.PlanMotion, request)

    # --- stop, wait, status --------------------------------------------------
    def stop(self, category=2):
        """Stops now: category 0 (power off), 1 (stop, then off), 2 (stop)."""
        return self._call(self._motion.Stop,
                          _m.StopRequest(category=_stop_category(category)))

    def wait(self, motion_id, timeout_s=None, check=True):
        """Waits until the motion ends; raises D2DeltaError (ABORTED) unless
        it succeeded (check=False returns the status whatever happened)."""
        from ._client import D2DeltaError  # noqa: circular at import time
        try:
            status = self._motion.WaitMotion(
                _m.WaitMotionRequest(motion_id=motion_id),
                timeout=timeout_s if timeout_s is not None else 3600.0).motion
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None
        if check and status.outcome != _m.MOTION_OUTCOME_SUCCEEDED:
            raise D2DeltaError(
                grpc.StatusCode.ABORTED,
                f"motion {motion_id} {_m.MotionOutcome.Name(status.outcome)}: "
                f"{status.end_reason}")
        return status

    def motion(self, motion_id):
        return self._call(self._motion.GetMotion,
                          _m.GetMotionRequest(motion_id=motion_id)).motion

    def state(self, frame=None):
        """The RobotState now (GetRobotState); its `tcp` is the TCP in work
        frame `frame` (None: the robot frame)."""
        return self._call(self._motion.GetRobotState,
                          _m.GetRobotStateRequest(frame=frame or "")).state

    def cancel(self, motion_id, category=2):
        """Stops motion `motion_id` and no other (CancelMotion), by stop
        category 0, 1 or 2 (default: a controlled hold on its path). Returns
        the CancelMotionResponse: `cancelled` is False when it had already
        ended (then nothing was done)."""
        return self._call(self._motion.CancelMotion, _m.CancelMotionRequest(
            motion_id=motion_id, category=_stop_category(category)))

    def follow(self, motion_id, interval_s=0.1):
        """Yields MotionStatus messages of one motion (WatchMotion), with
        its progress: at once, every `interval_s` (>= 10 ms) and when an
        output event fires, the last one showing how it ended."""
        from ._client import D2DeltaError  # noqa: circular at import time
        stream = self._motion.WatchMotion(_m.WatchMotionRequest(
            motion_id=motion_id, interval=_duration(interval_s)))
        try:
            for message in stream:
                yield message.motion
        except grpc.RpcError as error:
            if error.code() != grpc.StatusCode.CANCELLED:
                raise D2DeltaError.from_rpc_error(error) from None
        finally:
            stream.cancel()

    def motions(self, page_size=100):
        """Every motion the server remembers, newest first (ListMotions,
        page by page)."""
        token = ""
        while True:
            page = self._call(self._motion.ListMotions, _m.ListMotionsRequest(
                page_size=page_size, page_token=token))
            yield from page.motions
            token = page.next_page_token
            if not token:
                return

    def watch(self, interval_s=0.01, frame=None):
        """Yields RobotState messages at the requested interval (>= 1 ms),
        `tcp` in work frame `frame` (None: the robot frame; an unknown frame
        raises NOT_FOUND)."""
        from ._client import D2DeltaError  # noqa: circular at import time
        request = _m.StreamStateRequest(interval=_duration(interval_s),
                                        frame=frame or "")
        stream = self._motion.StreamState(request)
        try:
            for message in stream:
                yield message.state
        except grpc.RpcError as error:
            if error.code() != grpc.StatusCode.CANCELLED:
                raise D2DeltaError.from_rpc_error(error) from None
        finally:
            stream.cancel()

    # --- records -------------------------------------------------------------
    def record(self, motion_id):
        """GetExecutionRecordResponse: planned vs measured samples."""
        return self._call(self._motion.GetExecutionRecord,
                          _m.GetExecutionRecordRequest(motion_id=motion_id))

    def record_csv(self, motion_id, path):
        """Writes the record as CSV (RECORD_CSV_COLUMNS); returns the rows."""
        rec = self.record(motion_id)
        rows = []
        for s in rec.samples:
            p, m = s.planned_tool, s.measured_tool
            rows.append((
                s.time_s, int(s.braking),
                p.position.x_mm, p.position.y_mm, p.velocity.vx_mm_per_s,
                p.velocity.vy_mm_per_s, p.acceleration.ax_mm_per_s2,
                p.acceleration.ay_mm_per_s2,
                m.position.x_mm, m.position.y_mm, m.velocity.vx_mm_per_s,
                m.velocity.vy_mm_per_s, m.acceleration.ax_mm_per_s2,
                m.acceleration.ay_mm_per_s2,
                s.commanded.theta1_rad, s.commanded.theta4_rad,
                s.measured_joints.position.theta1_rad,
                s.measured_joints.position.theta4_rad))
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(RECORD_CSV_COLUMNS)
            w.writerows(rows)
        return rows

    # --- debug ---------------------------------------------------------------
    def inject_fault(self, fault, clear=False):
        """Simulated backend only: 'drive_theta1', 'drive_theta4',
        'encoder_dropout', 'comm_timeout', 'emergency_stop'."""
        self._call(self._debug.InjectFault,
                   _d.InjectFaultRequest(fault=_FAULTS[fault], clear=clear))


def motion_stubs(channel):
    return _mg.MotionServiceStub(channel), _dg.DebugServiceStub(channel)
