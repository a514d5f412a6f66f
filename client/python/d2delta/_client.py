"""The wrapper around the generated stubs (see the package docstring)."""

import math

import grpc

from d2delta.v1 import kinematics_service_pb2 as _k
from d2delta.v1 import kinematics_service_pb2_grpc as _kg
from d2delta.v1 import robot_service_pb2 as _r
from d2delta.v1 import robot_service_pb2_grpc as _rg
from d2delta.v1 import types_pb2 as types
from d2delta.v1 import workspace_service_pb2 as _w
from d2delta.v1 import workspace_service_pb2_grpc as _wg

from ._channel import make_channel
from ._errors import ErrorReason, reason_of
from ._calibration import CalibrationMixin, calibration_stub
from ._cell import CellMixin, cell_stub
from ._jog import JogMixin
from ._motion import MotionMixin, motion_stubs

# The environment's google.rpc if there is one, else the package's own
# copy (_rpc.py says why).
from ._rpc import error_details_pb2 as _details
from ._rpc import status_pb2 as _status


class D2DeltaError(Exception):
    """A failed call: gRPC code, message, and the server's ErrorInfo:
    `reason` (an ErrorReason; UNSPECIFIED for statuses of the gRPC library
    itself), `field` and `metadata` (holder, motion_id, value, limit, ...:
    docs/api.md "Errors")."""

    def __init__(self, code, message, reason="", field="", metadata=None):
        reason = reason_of(reason) if reason else ErrorReason.UNSPECIFIED
        super().__init__(f"{code.name}: {message}" +
                         (f" [{reason.value}]" if reason.value !=
                          "UNSPECIFIED" else ""))
        self.code = code
        self.message = message
        self.reason = reason
        self.field = field
        self.metadata = dict(metadata or {})

    @classmethod
    def from_rpc_error(cls, error):
        reason = field = ""
        metadata = {}
        if _status is not None:
            for key, value in error.trailing_metadata() or ():
                if key != "grpc-status-details-bin":
                    continue
                status = _status.Status.FromString(value)
                for any_detail in status.details:
                    info = _details.ErrorInfo()
                    if any_detail.Unpack(info):
                        reason = info.reason
                        metadata = dict(info.metadata)
                        field = metadata.get("field", "")
        return cls(error.code(), error.details(), reason, field, metadata)


def _elbow(mode):
    if mode is None:
        return types.ELBOW_MODE_UNSPECIFIED
    return {"out": types.ELBOW_MODE_OUT, "in": types.ELBOW_MODE_IN}[mode]


class Robot(MotionMixin, JogMixin, CalibrationMixin, CellMixin):
    """A connection to d2deltad. Use connect(); close() or use `with`.
    Motion methods (lease, enable, move_*, plan, stop, watch, record) come
    from MotionMixin (_motion.py); taught points, work frames and the tool
    offset (teach, points, set_frame, set_tool_offset, ...) from CellMixin
    (_cell.py)."""

    def __init__(self, channel, timeout, closable=None):
        self._channel = channel
        self._closable = closable if closable is not None else channel
        self._timeout = timeout
        self._robot = _rg.RobotServiceStub(channel)
        self._kin = _kg.KinematicsServiceStub(channel)
        self._ws = _wg.WorkspaceServiceStub(channel)
        self._motion, self._debug = motion_stubs(channel)
        self._calibration = calibration_stub(channel)
        self._cell = cell_stub(channel)
        self._lease_id = ""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        self._closable.close()

    def _call(self, method, request):
        try:
            return method(request, timeout=self._timeout)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None

    # --- robot -----------------------------------------------------------
    def info(self):
        """GetRobotInfoResponse: geometry in use, limits, modes, version."""
        return self._call(self._robot.GetRobotInfo, _r.GetRobotInfoRequest())

    def health(self, service=""):
        """'SERVING', 'NOT_SERVING', ... of the server (or one service)."""
        request = b"" if not service else _health_request(service)
        try:
            raw = self._channel.unary_unary(
                "/grpc.health.v1.Health/Check",
                request_serializer=lambda r: r,
                response_deserializer=lambda b: b,
            )(request, timeout=self._timeout)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None
        # HealthCheckResponse { ServingStatus status = 1; } as a varint.
        status = raw[1] if len(raw) >= 2 and raw[0] == 0x08 else 0
        return {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING",
                3: "SERVICE_UNKNOWN"}.get(status, "UNKNOWN")

    # --- kinematics ------------------------------------------------------
    def fk(self, theta1_rad, theta4_rad, assembly_mode=None):
        """Forward kinematics: the whole Configuration (tool, elbows, ...)."""
        request = _k.ForwardKinematicsRequest(
            joints=types.JointAngles(theta1_rad=theta1_rad,
                                     theta4_rad=theta4_rad))
        if assembly_mode is not None:
            request.assembly_mode = {"down": types.ASSEMBLY_MODE_DOWN,
                                     "up": types.ASSEMBLY_MODE_UP}[assembly_mode]
        return self._call(self._kin.ForwardKinematics, request).configuration

    def ik(self, x_mm, y_mm, left=None, right=None):
        """Checked IK in the configured modes (JointAngles); with left/right
        ("out" or "in") that working mode, reach checked only (IkSolution)."""
        request = _k.InverseKinematicsRequest(
            tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm),
            working_mode=types.WorkingMode(left=_elbow(left),
                                           right=_elbow(right)))
        solution = self._call(self._kin.InverseKinematics, request).solutions[0]
        return solution.joints if left is None and right is None else solution

    def ik_all(self, x_mm, y_mm):
        """All four working modes: a list of IkSolution."""
        request = _k.InverseKinematicsRequest(
            tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm), all_solutions=True)
        return list(self._call(self._kin.InverseKinematics, request).solutions)

    def jacobian(self, theta1_rad, theta4_rad):
        """ComputeJacobianResponse: tool Jacobian, J_o, J_q, singularity."""
        return self._call(self._kin.ComputeJacobian, _k.ComputeJacobianRequest(
            joints=types.JointAngles(theta1_rad=theta1_rad,
                                     theta4_rad=theta4_rad)))

    def forward_motion(self, joint_motion):
        return self._call(self._kin.ForwardMotion, _k.ForwardMotionRequest(
            joint_motion=joint_motion)).tool_motion

    def inverse_motion(self, tool_motion):
        return self._call(self._kin.InverseMotion, _k.InverseMotionRequest(
            tool_motion=tool_motion)).joint_motion

    def batch_ik(self, x_mm, y_mm):
        """Checked IK of many points: (theta1_rad, theta4_rad, statuses) as
        lists (statuses are d2delta.v1.PointStatus values)."""
        r = self._call(self._kin.BatchInverseKinematics,
                       _k.BatchInverseKinematicsRequest(x_mm=list(x_mm),
                                                        y_mm=list(y_mm)))
        return list(r.theta1_rad), list(r.theta4_rad), list(r.statuses)

    def batch_fk(self, theta1_rad, theta4_rad):
        r = self._call(self._kin.BatchForwardKinematics,
                       _k.BatchForwardKinematicsRequest(
                           theta1_rad=list(theta1_rad),
                           theta4_rad=list(theta4_rad)))
        return list(r.x_mm), list(r.y_mm), list(r.statuses)

    def stream_ik(self, chunks):
        """IK over a stream: `chunks` yields (x_mm list, y_mm list); yields
        (theta1_rad, theta4_rad, statuses) per chunk, in order."""
        requests = (_k.StreamInverseKinematicsRequest(x_mm=list(x),
                                                      y_mm=list(y))
                    for x, y in chunks)
        try:
            for r in self._kin.StreamInverseKinematics(requests,
                                                       timeout=self._timeout):
                yield list(r.theta1_rad), list(r.theta4_rad), list(r.statuses)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None

    # --- workspace -------------------------------------------------------
    def reach(self, x_mm, y_mm):
        """CheckReachabilityResponse: reachable, failure, excess, message."""
        return self._call(self._ws.CheckReachability,
                          _w.CheckReachabilityRequest(
                              tool=types.ToolPoint(x_mm=x_mm, y_mm=y_mm)))

    def workspace_boundary(self, vertex_spacing_mm=0.0):
        return self._call(self._ws.GetWorkspaceBoundary,
                          _w.GetWorkspaceBoundaryRequest(
                              vertex_spacing_mm=vertex_spacing_mm))

    def workspace_extremes(self):
        return list(self._call(self._ws.GetWorkspaceExtremes,
                               _w.GetWorkspaceExtremesRequest()).corners)

    def inscribed_rectangle(self):
        return self._call(self._ws.GetInscribedRectangle,
                          _w.GetInscribedRectangleRequest()).rectangle

    def check_segment(self, start, end):
        """PathCheckResult of the segment start -> end ((x, y) tuples)."""
        return self._call(self._ws.CheckSegment, _w.CheckSegmentRequest(
            start=types.ToolPoint(x_mm=start[0], y_mm=start[1]),
            end=types.ToolPoint(x_mm=end[0], y_mm=end[1]))).result

    def check_arc(self, center, radius_mm, start_angle_rad=0.0,
                  sweep_rad=2 * math.pi):
        return self._call(self._ws.CheckArc, _w.CheckArcRequest(
            center=types.ToolPoint(x_mm=center[0], y_mm=center[1]),
            radius_mm=radius_mm, start_angle_rad=start_angle_rad,
            sweep_rad=sweep_rad)).result


def _health_request(service):
    data = service.encode()
    return bytes([0x0A, len(data)]) + data  # field 1, length-delimited


def connect(target="127.0.0.1:50051", timeout=10.0, *, token=None,
            tls=None, tls_ca=None, tls_cert=None, tls_key=None,
            tls_server_name=None):
    """Opens a channel to d2deltad at `target` (host:port).

    token: sent as "authorization: Bearer TOKEN" with every call.
    tls: TLS with the system's roots; tls_ca: a CA bundle (PEM file) for
    the server's certificate instead; tls_cert/tls_key: the client's
    certificate and key (mutual TLS); tls_server_name: the name to check in
    the server's certificate. Unset ones come from D2DELTA_TOKEN,
    D2DELTA_TLS_CA, D2DELTA_TLS_CERT, D2DELTA_TLS_KEY,
    D2DELTA_TLS_SERVER_NAME (docs/security.md)."""
    channel, closable = make_channel(target, token, tls, tls_ca, tls_cert,
                                     tls_key, tls_server_name)
    return Robot(channel, timeout, closable)
