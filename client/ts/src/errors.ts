// Typed errors: the reason and the facts a d2deltad error carries in its
// google.rpc.ErrorInfo detail (docs/api.md, "Errors and what to do about
// them"), so that a client never parses the English message.
import { Code, ConnectError } from "@connectrpc/connect";
import { ErrorReason } from "@d2delta/gen/d2delta/v1/error_reason_pb.js";
import {
  BadRequestSchema,
  ErrorInfoSchema,
} from "@d2delta/gen/google/rpc/error_details_pb.js";

/** The ErrorInfo domain of every d2delta error. */
export const ERROR_DOMAIN = "d2delta.v1";

/** What an error says, as plain data (toD2DeltaError makes it a typed Error). */
export interface ErrorDescription {
  code: Code;
  /** The gRPC name of the code: "FAILED_PRECONDITION". */
  codeName: string;
  /** The server's message, without the code prefix. */
  message: string;
  /** UNSPECIFIED when the error carries no d2delta ErrorInfo (a transport error, a network failure). */
  reason: ErrorReason;
  /** The reason as the server sent it ("LEASE_HELD"), or "" without one. */
  reasonName: string;
  /** holder, field, value, limit, motion_id, jog_id, state, role, required_role, ... */
  metadata: Record<string, string>;
  /** The request fields a google.rpc.BadRequest names. */
  badFields: string[];
  /** metadata.field (the request field path: "limits.tool_speed_mm_per_s"), or "". */
  field: string;
  /** metadata.value and metadata.limit (decimal text), or "". */
  value: string;
  limit: string;
  cause: unknown;
}

const codeNames: Record<Code, string> = {
  [Code.Canceled]: "CANCELLED",
  [Code.Unknown]: "UNKNOWN",
  [Code.InvalidArgument]: "INVALID_ARGUMENT",
  [Code.DeadlineExceeded]: "DEADLINE_EXCEEDED",
  [Code.NotFound]: "NOT_FOUND",
  [Code.AlreadyExists]: "ALREADY_EXISTS",
  [Code.PermissionDenied]: "PERMISSION_DENIED",
  [Code.ResourceExhausted]: "RESOURCE_EXHAUSTED",
  [Code.FailedPrecondition]: "FAILED_PRECONDITION",
  [Code.Aborted]: "ABORTED",
  [Code.OutOfRange]: "OUT_OF_RANGE",
  [Code.Unimplemented]: "UNIMPLEMENTED",
  [Code.Internal]: "INTERNAL",
  [Code.Unavailable]: "UNAVAILABLE",
  [Code.DataLoss]: "DATA_LOSS",
  [Code.Unauthenticated]: "UNAUTHENTICATED",
};

export function codeName(code: Code): string {
  return codeNames[code] ?? `CODE_${code}`;
}

/** The ErrorReason value named by an ErrorInfo reason string ("LEASE_HELD"). */
export function reasonFromName(name: string): ErrorReason {
  const value = (ErrorReason as unknown as Record<string, number | undefined>)[name];
  return typeof value === "number" ? (value as ErrorReason) : ErrorReason.UNSPECIFIED;
}

/**
 * The key under which a typed error (error_classes.ts) keeps its
 * description, so that describeError of one returns what it was made from
 * instead of wrapping it as UNKNOWN.
 */
export const DESCRIPTION: unique symbol = Symbol.for("@d2delta/client.ErrorDescription");

/** Whatever was thrown, described (ConnectError.from wraps non-Connect errors as UNKNOWN). */
export function describeError(error: unknown): ErrorDescription {
  const own = (error as { [DESCRIPTION]?: ErrorDescription } | null)?.[DESCRIPTION];
  if (own !== undefined) return own;
  const ce = ConnectError.from(error);
  let reasonName = "";
  let metadata: Record<string, string> = {};
  for (const info of ce.findDetails(ErrorInfoSchema)) {
    if (info.domain === ERROR_DOMAIN || reasonName === "") {
      reasonName = info.reason;
      metadata = { ...info.metadata };
    }
  }
  const badFields = ce.findDetails(BadRequestSchema).flatMap((b) =>
    b.fieldViolations.map((v) => v.field));
  return {
    code: ce.code,
    codeName: codeName(ce.code),
    message: ce.rawMessage,
    reason: reasonFromName(reasonName),
    reasonName,
    metadata,
    badFields,
    field: metadata["field"] ?? badFields[0] ?? "",
    value: metadata["value"] ?? "",
    limit: metadata["limit"] ?? "",
    cause: error,
  };
}

/** The reason of an error, UNSPECIFIED when it has none. */
export function reasonOf(error: unknown): ErrorReason {
  return describeError(error).reason;
}

/** As d2ctl prints it: "FAILED_PRECONDITION: ... (reason LEASE_HELD; holder=cell-hmi)". */
export function formatError(error: unknown): string {
  return formatDescription(describeError(error));
}

export function formatDescription(e: ErrorDescription): string {
  const facts = Object.entries(e.metadata).map(([k, v]) => `${k}=${v}`);
  const tail = e.reasonName !== ""
    ? ` (reason ${e.reasonName}${facts.length ? "; " + facts.join(", ") : ""})`
    : "";
  return `${e.codeName}: ${e.message}${tail}`;
}
