"""Requests and answers of MotionService and DebugService, shared by
d2delta.Robot and d2delta.aio.Robot (_ops.py). Units: mm, rad, s.

Moves wait for their end by default in both clients (wait=False returns the
MotionStatus once started) and raise MotionFailedError when the motion does
not succeed. Cartesian targets are tool centre point (TCP) positions in the
work frame `frame` (None: the robot frame); `point=` names a taught point.
"""

import csv
import os
from typing import (Any, Dict, Iterable, List, Optional, Sequence, Tuple,
                    Union)

from d2delta.v1 import debug_service_pb2 as _d
from d2delta.v1 import motion_service_pb2 as _m
from d2delta.v1 import types_pb2 as types

from ._errors import MotionFailedError
from ._ops import Point, Unary, duration, identity, tool_point

LIMIT_FIELDS = ("tool_speed_mm_per_s", "tool_acceleration_mm_per_s2",
                "tool_jerk_mm_per_s3", "joint_velocity_rad_per_s",
                "joint_acceleration_rad_per_s2", "joint_jerk_rad_per_s3")

#: An output event: (output, value, at), `at` an arc length in mm or
#: ("waypoint", index).
Event = Tuple[int, bool, Union[float, Tuple[str, int]]]

FAULTS = {
    "drive_theta1": _d.SIMULATED_FAULT_DRIVE_THETA1,
    "drive_theta4": _d.SIMULATED_FAULT_DRIVE_THETA4,
    "encoder_dropout": _d.SIMULATED_FAULT_ENCODER_DROPOUT,
    "comm_timeout": _d.SIMULATED_FAULT_COMM_TIMEOUT,
    "emergency_stop": _d.SIMULATED_FAULT_EMERGENCY_STOP,
}

JOG_MODES = {"joint": _m.JOG_MODE_JOINT, "cartesian": _m.JOG_MODE_CARTESIAN}

#: How long a wait() without timeout_s may take, s (a WaitMotion needs a
#: deadline: without one the server applies limits.default_wait_timeout).
WAIT_FOREVER_S = 3600.0


def stop_category(category: int) -> "_m.StopCategory.ValueType":
    """IEC 60204-1 category 0, 1 or 2 -> the StopCategory named by what it
    does (the enum's wire numbers are not the category numbers)."""
    table = {0: _m.STOP_CATEGORY_IMMEDIATE_POWER_OFF,
             1: _m.STOP_CATEGORY_CONTROLLED_POWER_OFF,
             2: _m.STOP_CATEGORY_CONTROLLED_HOLD}
    if category not in table:
        raise ValueError(f"category = {category!r} must be 0, 1 or 2")
    return table[category]


def joint_move(theta1_rad: Optional[float], theta4_rad: Optional[float],
               point: Optional[str]) -> _m.JointMove:
    """A JointMove to the joints or the taught point (both given: both are
    sent, and the server refuses them)."""
    move = _m.JointMove(taught_point=point or "")
    if theta1_rad is not None or theta4_rad is not None or point is None:
        if theta1_rad is None or theta4_rad is None:
            raise TypeError("give theta1_rad and theta4_rad, or point=")
        move.target.CopyFrom(types.JointAngles(theta1_rad=theta1_rad,
                                               theta4_rad=theta4_rad))
    return move


def linear_move(x_mm: Optional[float], y_mm: Optional[float],
                frame: Optional[str], point: Optional[str]) -> _m.LinearMove:
    """A LinearMove to the TCP target in `frame` or to the taught point."""
    move = _m.LinearMove(taught_point=point or "", frame=frame or "")
    if x_mm is not None or y_mm is not None or point is None:
        if x_mm is None or y_mm is None:
            raise TypeError("give x_mm and y_mm, or point=")
        move.target.CopyFrom(types.ToolPoint(x_mm=x_mm, y_mm=y_mm))
    return move


def arc_move(center: Point, sweep_rad: Optional[float],
             turns: Optional[float], radius_mm: Optional[float],
             start_angle_rad: Optional[float], frame: Optional[str]
             ) -> _m.ArcMove:
    move = _m.ArcMove(center=tool_point(center), sweep_rad=sweep_rad or 0.0,
                      turns=turns or 0.0, frame=frame or "")
    if radius_mm is not None:
        move.radius_mm = radius_mm
    if start_angle_rad is not None:
        move.start_angle_rad = start_angle_rad
    return move


def path_move(waypoints: Iterable[Point], blend_mm: float,
              frame: Optional[str]) -> _m.PathMove:
    return _m.PathMove(waypoints=[tool_point(p) for p in waypoints],
                       blend_mm=blend_mm, frame=frame or "")


def events(items: Optional[Iterable[Event]]) -> List[_m.OutputEvent]:
    """OutputEvent messages from (output, value, at) tuples: `at` is an
    arc length in mm (float) or ("waypoint", i)."""
    out = []
    for output, value, at in items or ():
        e = _m.OutputEvent(output=output, value=value)
        if isinstance(at, tuple):
            if len(at) != 2 or at[0] != "waypoint":
                raise ValueError(f"event at = {at!r} must be an arc length "
                                 "in mm or ('waypoint', index)")
            e.waypoint = at[1]
        else:
            e.arc_length_mm = float(at)
        out.append(e)
    return out


def limits(kwargs: Dict[str, float]) -> _m.MotionLimits:
    unknown = set(kwargs) - set(LIMIT_FIELDS)
    if unknown:
        raise TypeError(f"unknown limit(s): {sorted(unknown)}; "
                        f"known: {LIMIT_FIELDS}")
    return _m.MotionLimits(**kwargs)


# --- lease and power ---------------------------------------------------------
def acquire_lease(holder: str, ttl_s: Optional[float], take_over: bool
                  ) -> Unary[Tuple[_m.Lease, str]]:
    """(the Lease, the previous holder or "")."""
    if take_over:
        request: Any = _m.TakeOverLeaseRequest(holder=holder)
        method = "TakeOverLease"
    else:
        request = _m.AcquireLeaseRequest(holder=holder)
        method = "AcquireLease"
    if ttl_s is not None:
        request.ttl.CopyFrom(duration(ttl_s))
    return Unary("motion", method, request,
                 lambda r: (r.lease, getattr(r, "previous_holder", "")))


def renew_lease(lease_id: str) -> Unary[_m.RenewLeaseResponse]:
    return Unary("motion", "RenewLease",
                 _m.RenewLeaseRequest(lease_id=lease_id), identity)


def release_lease(lease_id: str) -> Unary[_m.ReleaseLeaseResponse]:
    return Unary("motion", "ReleaseLease",
                 _m.ReleaseLeaseRequest(lease_id=lease_id), identity)


def enable(lease_id: str) -> Unary[_m.RobotState]:
    return Unary("motion", "Enable", _m.EnableRequest(lease_id=lease_id),
                 lambda r: r.state)


def disable() -> Unary[_m.DisableResponse]:
    return Unary("motion", "Disable", _m.DisableRequest(), identity)


def reset_faults(lease_id: str) -> Unary[_m.RobotState]:
    return Unary("motion", "ResetFaults",
                 _m.ResetFaultsRequest(lease_id=lease_id), lambda r: r.state)


# --- moves -------------------------------------------------------------------
_MOVES = {"joints": ("MoveJoints", _m.MoveJointsRequest),
          "linear": ("MoveLinear", _m.MoveLinearRequest),
          "arc": ("MoveArc", _m.MoveArcRequest),
          "path": ("MovePath", _m.MovePathRequest)}


def move(kind: str, lease_id: str, move_message: Any, preempt: bool,
         limit_args: Dict[str, Any]) -> Unary[_m.MotionStatus]:
    """A move of `kind` ("joints", "linear", "arc", "path"). limit_args:
    MotionLimits fields, and request_id= (a retry with the same id gets the
    first call's motion and never moves again: docs/api.md "Retries")."""
    args = dict(limit_args)
    request_id = str(args.pop("request_id", ""))
    method, request_type = _MOVES[kind]
    request = request_type(lease_id=lease_id, move=move_message,
                           limits=limits(args), preempt=preempt,
                           request_id=request_id)
    return Unary("motion", method, request, lambda r: r.motion)


def plan(joints: Union[None, str, Tuple[float, float]],
         line: Union[None, str, Point], arc: Optional[Dict[str, Any]],
         path: Optional[Sequence[Point]], blend_mm: float,
         frame: Optional[str], start: Optional[Tuple[float, float]],
         sample_interval_s: float, limit_args: Dict[str, float]
         ) -> Unary[_m.PlanMotionResponse]:
    request = _m.PlanMotionRequest(limits=limits(limit_args))
    request.sample_interval.CopyFrom(duration(sample_interval_s))
    if joints is not None:
        request.joints.CopyFrom(
            joint_move(None, None, joints) if isinstance(joints, str)
            else joint_move(joints[0], joints[1], None))
    elif line is not None:
        request.linear.CopyFrom(
            linear_move(None, None, frame, line) if isinstance(line, str)
            else linear_move(line[0], line[1], frame, None))
    elif arc is not None:
        request.arc.CopyFrom(arc_move(
            arc["center"], arc.get("sweep_rad"), arc.get("turns"),
            arc.get("radius_mm"), arc.get("start_angle_rad"), frame))
    elif path is not None:
        request.path.CopyFrom(path_move(path, blend_mm, frame))
    if start is not None:
        request.start.theta1_rad, request.start.theta4_rad = start
    return Unary("motion", "PlanMotion", request, identity)


# --- stop, wait, status --------------------------------------------------------
def stop(category: int) -> Unary[_m.StopResponse]:
    return Unary("motion", "Stop",
                 _m.StopRequest(category=stop_category(category)), identity)


def wait_request(motion_id: int) -> _m.WaitMotionRequest:
    return _m.WaitMotionRequest(motion_id=motion_id)


def checked(status: _m.MotionStatus, check: bool) -> _m.MotionStatus:
    """`status`, or MotionFailedError when check is set and the motion did
    not succeed."""
    if check and status.outcome != _m.MOTION_OUTCOME_SUCCEEDED:
        raise MotionFailedError(status)
    return status


def motion(motion_id: int) -> Unary[_m.MotionStatus]:
    return Unary("motion", "GetMotion", _m.GetMotionRequest(
        motion_id=motion_id), lambda r: r.motion)


def state(frame: Optional[str]) -> Unary[_m.RobotState]:
    return Unary("motion", "GetRobotState",
                 _m.GetRobotStateRequest(frame=frame or ""), lambda r: r.state)


def cancel(motion_id: int, category: int) -> Unary[_m.CancelMotionResponse]:
    return Unary("motion", "CancelMotion", _m.CancelMotionRequest(
        motion_id=motion_id, category=stop_category(category)), identity)


def follow_request(motion_id: int, interval_s: float
                   ) -> _m.WatchMotionRequest:
    return _m.WatchMotionRequest(motion_id=motion_id,
                                 interval=duration(interval_s))


def watch_request(interval_s: float, frame: Optional[str]
                  ) -> _m.StreamStateRequest:
    return _m.StreamStateRequest(interval=duration(interval_s),
                                 frame=frame or "")


def list_motions(page_size: int, token: str
                 ) -> Unary[_m.ListMotionsResponse]:
    return Unary("motion", "ListMotions", _m.ListMotionsRequest(
        page_size=page_size, page_token=token), identity)


def record(motion_id: int) -> Unary[_m.GetExecutionRecordResponse]:
    return Unary("motion", "GetExecutionRecord", _m.GetExecutionRecordRequest(
        motion_id=motion_id), identity)


def set_speed_override(lease_id: str, percent: float) -> Unary[float]:
    return Unary("motion", "SetSpeedOverride", _m.SetSpeedOverrideRequest(
        lease_id=lease_id, speed_override_percent=percent),
        lambda r: r.speed_override_percent)


def jog_first(lease_id: str, mode: str, frame: Optional[str],
              fractions: Tuple[float, float]) -> _m.JogRequest:
    """The first JogRequest of a jog (names the lease, mode and frame)."""
    if mode not in JOG_MODES:
        raise ValueError(f"mode = {mode!r} must be one of "
                         f"{sorted(JOG_MODES)}")
    return _m.JogRequest(lease_id=lease_id, mode=JOG_MODES[mode],
                         frame=frame or "", axis1_fraction=fractions[0],
                         axis2_fraction=fractions[1])


def jog_command(fractions: Tuple[float, float]) -> _m.JogRequest:
    return _m.JogRequest(axis1_fraction=fractions[0],
                         axis2_fraction=fractions[1])


# --- debug -------------------------------------------------------------------
def inject_fault(fault: str, clear: bool) -> Unary[_d.InjectFaultResponse]:
    if fault not in FAULTS:
        raise ValueError(f"fault = {fault!r} must be one of {sorted(FAULTS)}")
    return Unary("debug", "InjectFault",
                 _d.InjectFaultRequest(fault=FAULTS[fault], clear=clear),
                 identity)


def delay_replies(method: str, delay_s: float, count: int
                  ) -> Unary[_d.DelayRepliesResponse]:
    return Unary("debug", "DelayReplies", _d.DelayRepliesRequest(
        method=method, delay=duration(delay_s), count=count), identity)


#: Columns of the execution-record CSV (same as `d2ctl record --csv`).
RECORD_CSV_COLUMNS = (
    "time_s", "braking",
    "planned_x_mm", "planned_y_mm", "planned_vx_mm_per_s", "planned_vy_mm_per_s",
    "planned_ax_mm_per_s2", "planned_ay_mm_per_s2",
    "measured_x_mm", "measured_y_mm", "measured_vx_mm_per_s",
    "measured_vy_mm_per_s", "measured_ax_mm_per_s2", "measured_ay_mm_per_s2",
    "commanded_theta1_rad", "commanded_theta4_rad",
    "measured_theta1_rad", "measured_theta4_rad")


def record_rows(rec: _m.GetExecutionRecordResponse
                ) -> List[Tuple[float, ...]]:
    """The record's samples as rows of RECORD_CSV_COLUMNS."""
    rows: List[Tuple[float, ...]] = []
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
    return rows


def write_record_csv(rec: _m.GetExecutionRecordResponse,
                     path: Union[str, "os.PathLike[str]"]
                     ) -> List[Tuple[float, ...]]:
    """Writes the record to `path` as CSV (a header of RECORD_CSV_COLUMNS,
    then record_rows()); returns the rows. Both clients' record_csv."""
    rows = record_rows(rec)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(RECORD_CSV_COLUMNS)
        w.writerows(rows)
    return rows
