// Typed errors: one class per kind of trouble, chosen by the error's reason
// (d2delta.v1.ErrorReason; docs/api.md "Errors and what to do about them"),
// so that a caller writes `catch (e) { if (e instanceof LeaseError) ... }`
// instead of comparing codes. Every class carries the facts of the server's
// ErrorInfo: code, reason, field, value, limit and all metadata.
import { Code, ConnectError } from "@connectrpc/connect";
import { ErrorReason } from "@d2delta/gen/d2delta/v1/error_reason_pb.js";
import type { MotionStatus } from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { MotionOutcome } from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { DESCRIPTION, describeError, formatDescription, type ErrorDescription } from "./errors.js";

/** The root of every error @d2delta/client throws. `message` is formatError's text. */
export class D2DeltaError extends Error {
  readonly [DESCRIPTION]: ErrorDescription;
  readonly code: Code;
  /** The gRPC name of the code: "FAILED_PRECONDITION". */
  readonly codeName: string;
  /** The server's message alone (`message` adds code, reason and facts). */
  readonly rawMessage: string;
  /** UNSPECIFIED when the error carries no d2delta ErrorInfo (a transport error, a network failure). */
  readonly reason: ErrorReason;
  /** The reason as the server sent it ("LEASE_HELD"), or "". */
  readonly reasonName: string;
  /** The request field ("limits.tool_speed_mm_per_s"), or "". */
  readonly field: string;
  /** metadata.value and metadata.limit (decimal text), or "". */
  readonly value: string;
  readonly limit: string;
  /** holder, motion_id, jog_id, state, role, required_role, ... */
  readonly metadata: Record<string, string>;
  /** The request fields a google.rpc.BadRequest names. */
  readonly badFields: string[];

  constructor(description: ErrorDescription) {
    super(formatDescription(description), { cause: description.cause });
    this.name = new.target.name;
    this[DESCRIPTION] = description;
    this.code = description.code;
    this.codeName = description.codeName;
    this.rawMessage = description.message;
    this.reason = description.reason;
    this.reasonName = description.reasonName;
    this.field = description.field;
    this.value = description.value;
    this.limit = description.limit;
    this.metadata = description.metadata;
    this.badFields = description.badFields;
  }
}

/** A malformed request: NaN, an empty or unknown value, a reused request_id. Fix the request. */
export class InvalidArgumentError extends D2DeltaError {}
/** A target or limit outside what the robot can do (field, value, limit name it). */
export class OutOfRangeError extends D2DeltaError {}
/** A point farther than the arms reach (CheckReachability says by how much). */
export class BeyondReachError extends OutOfRangeError {}
/** No taught point, frame, motion or job of that name or id. */
export class NotFoundError extends D2DeltaError {}
/** A taught point or work frame of that name exists. */
export class AlreadyExistsError extends D2DeltaError {}
/** The call needs the lease, or another client holds it (metadata holder). */
export class LeaseError extends D2DeltaError {}
/**
 * This client's lease is gone: it lapsed, another client took it over, or
 * the heartbeat could not renew it in time (then `cause` is the renewal's
 * error). Acquire a new lease.
 */
export class LeaseLostError extends LeaseError {}
/** The drives are disabled: Enable. */
export class NotEnabledError extends D2DeltaError {}
/** A controller or backend fault, the emergency stop, lost feedback, no homing. */
export class FaultError extends D2DeltaError {}
/** The robot is not in a state for this call: moving, jogging, stopping, not at a path's start. */
export class StateError extends D2DeltaError {}
/**
 * A stop, a preemption or the jog's deadman ended the call or the jog; or
 * (REQUEST_IN_PROGRESS) the first call with this request_id is still
 * running: retry shortly.
 */
export class InterruptedError extends D2DeltaError {}
/** Calibration does not apply here (CALIBRATION_NOT_APPLICABLE: this backend or state). */
export class CalibrationError extends D2DeltaError {}
/** The call's deadline passed before the command could start or the wait end. */
export class DeadlineError extends D2DeltaError {}
/** The caller cancelled (an AbortSignal). */
export class CancelledError extends D2DeltaError {}
/** The server cannot be reached or is shutting down: retry later. */
export class ConnectionError extends D2DeltaError {}
/** Too many streams or another server resource used up (metadata limit). */
export class ResourceExhaustedError extends D2DeltaError {}
/** No token or an unknown one. */
export class AuthenticationError extends D2DeltaError {}
/** The token's role is below the method's (metadata role, required_role). */
export class PermissionDeniedError extends D2DeltaError {}
/** Not offered by this server (a method of a backend without it, a client stream over HTTP). */
export class NotSupportedError extends D2DeltaError {}
/** A bug in the server: report it. */
export class ServerInternalError extends D2DeltaError {}

/** A motion that ended but did not succeed; `status` is its final MotionStatus. */
export class MotionFailedError extends D2DeltaError {
  readonly status: MotionStatus;
  constructor(status: MotionStatus) {
    super({
      code: Code.Aborted, codeName: "ABORTED",
      message: `motion ${status.motionId} ${MotionOutcome[status.outcome]}: ${status.endReason}`,
      reason: ErrorReason.UNSPECIFIED, reasonName: "",
      metadata: { motion_id: status.motionId.toString(), outcome: MotionOutcome[status.outcome] ?? "",
        end_reason: status.endReason },
      badFields: [], field: "", value: "", limit: "", cause: undefined,
    });
    this.status = status;
  }
}

type ErrorClass = new (description: ErrorDescription) => D2DeltaError;

/**
 * The class of each reason, as the Python client's (_BY_REASON in
 * client/python/d2delta/_errors.py; its names differ where TypeScript's
 * follow the status codes): a test walks the enum so that none is
 * missing, and checks this table against Python's.
 */
export const errorClassOfReason: Readonly<Record<Exclude<ErrorReason, ErrorReason.UNSPECIFIED>, ErrorClass>> = {
  [ErrorReason.NOT_FINITE]: InvalidArgumentError,
  [ErrorReason.INVALID_VALUE]: InvalidArgumentError,
  [ErrorReason.INVALID_GEOMETRY]: InvalidArgumentError,
  [ErrorReason.REQUEST_ID_REUSED]: InvalidArgumentError,
  [ErrorReason.LIMIT_EXCEEDED]: OutOfRangeError,
  [ErrorReason.BEYOND_REACH]: BeyondReachError,
  [ErrorReason.JOINT_LIMIT]: OutOfRangeError,
  [ErrorReason.ASSEMBLY_MODE]: OutOfRangeError,
  [ErrorReason.DOES_NOT_ASSEMBLE]: OutOfRangeError,
  [ErrorReason.SINGULARITY]: OutOfRangeError,
  [ErrorReason.NAME_TAKEN]: AlreadyExistsError,
  [ErrorReason.UNKNOWN_NAME]: NotFoundError,
  [ErrorReason.UNKNOWN_ID]: NotFoundError,
  [ErrorReason.LEASE_REQUIRED]: LeaseError,
  [ErrorReason.LEASE_HELD]: LeaseError,
  [ErrorReason.LEASE_EXPIRED]: LeaseLostError,
  [ErrorReason.LEASE_TAKEN]: LeaseLostError,
  [ErrorReason.NOT_ENABLED]: NotEnabledError,
  [ErrorReason.CONTROLLER_FAULT]: FaultError,
  [ErrorReason.EMERGENCY_STOP_ACTIVE]: FaultError,
  [ErrorReason.FAULT_PERSISTS]: FaultError,
  [ErrorReason.BACKEND_REFUSED]: FaultError,
  [ErrorReason.FEEDBACK_LOST]: FaultError,
  [ErrorReason.NOT_REFERENCED]: FaultError,
  [ErrorReason.CONTROLLER_STOPPING]: StateError,
  [ErrorReason.MOTION_RUNNING]: StateError,
  [ErrorReason.JOG_RUNNING]: StateError,
  [ErrorReason.NOT_AT_PATH_START]: StateError,
  [ErrorReason.NO_FAULT]: StateError,
  [ErrorReason.STATE_CHANGE_TIMEOUT]: StateError,
  [ErrorReason.CHANGE_UNDER_MOTION]: StateError,
  [ErrorReason.INTERRUPTED]: InterruptedError,
  [ErrorReason.DEADMAN_TIMEOUT]: InterruptedError,
  [ErrorReason.REQUEST_IN_PROGRESS]: InterruptedError,
  [ErrorReason.CALIBRATION_NOT_APPLICABLE]: CalibrationError,
  [ErrorReason.DEADLINE_PASSED]: DeadlineError,
  [ErrorReason.CALLER_CANCELLED]: CancelledError,
  [ErrorReason.SHUTTING_DOWN]: ConnectionError,
  [ErrorReason.TOO_MANY_STREAMS]: ResourceExhaustedError,
  [ErrorReason.RESOURCE_LIMIT]: ResourceExhaustedError,
  [ErrorReason.NOT_SUPPORTED]: NotSupportedError,
  [ErrorReason.TOKEN_MISSING]: AuthenticationError,
  [ErrorReason.TOKEN_INVALID]: AuthenticationError,
  [ErrorReason.ROLE_INSUFFICIENT]: PermissionDeniedError,
  [ErrorReason.INTERNAL_ERROR]: ServerInternalError,
};

/**
 * Errors without a d2delta reason (made by the transport or the gRPC
 * library: a refused connection, a client-side deadline, an abort) by code.
 */
const errorClassOfCode: Partial<Record<Code, ErrorClass>> = {
  [Code.Unavailable]: ConnectionError,
  [Code.DeadlineExceeded]: DeadlineError,
  [Code.Canceled]: CancelledError,
  [Code.Unauthenticated]: AuthenticationError,
  [Code.PermissionDenied]: PermissionDeniedError,
  [Code.ResourceExhausted]: ResourceExhaustedError,
  [Code.Unimplemented]: NotSupportedError,
  [Code.InvalidArgument]: InvalidArgumentError,
  [Code.Internal]: ServerInternalError,
};

/** Whatever was thrown, as the D2DeltaError of its reason (an instance of one is returned as it is). */
export function toD2DeltaError(error: unknown): D2DeltaError {
  if (error instanceof D2DeltaError) return error;
  const d = describeError(error);
  const byReason = d.reason === ErrorReason.UNSPECIFIED ? undefined : errorClassOfReason[d.reason];
  // fetch() rejects with a TypeError ("fetch failed") when nothing answers:
  // ConnectError.from calls that UNKNOWN, but it is a connection problem.
  const root = error instanceof ConnectError ? error.cause : error;
  const unreachable = d.code === Code.Unknown && d.reasonName === "" && root instanceof TypeError;
  const Class = byReason ?? (unreachable ? ConnectionError : errorClassOfCode[d.code]) ?? D2DeltaError;
  return new Class(d);
}

/** The promise of a generated client's call, rejecting with the D2DeltaError of its reason. */
export async function typed<T>(call: Promise<T>): Promise<T> {
  try {
    return await call;
  } catch (error) {
    throw toD2DeltaError(error);
  }
}
