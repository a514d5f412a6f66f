// The caller's role. The API has no method that names it (GetRobotInfo
// does not), so the HMI asks the server by calls that are refused before
// they do anything: each is a request the server rejects as malformed
// (INVALID_ARGUMENT, an empty name) once the caller may call it, and
// PERMISSION_DENIED (ROLE_INSUFFICIENT) when the role is too low. The
// authorizer runs before any validation (docs/security.md), so the answer
// says which, and nothing is created.
import { Code, ConnectError } from "@connectrpc/connect";
import { ErrorReason, Role, describeError, type GetRobotInfoResponse } from "@d2delta/client";
import { cell, robot } from "./api.js";

export class LoginError extends Error {}

/** Whether the caller may call a method, judged by how a refused probe was refused. */
async function allowed(probe: () => Promise<unknown>): Promise<boolean> {
  try {
    await probe();
    return true;  // not expected: the probes are malformed
  } catch (error) {
    const e = describeError(error);
    if (e.code === Code.PermissionDenied) return false;
    if (e.code === Code.Unauthenticated) throw new LoginError(`${e.codeName}: ${e.message}`);
    return true;
  }
}

export interface RoleAnswer {
  role: Role;
  source: string;
}

/** The caller's role; the token is known to be valid (GetRobotInfo answered). */
export async function discoverRole(): Promise<RoleAnswer> {
  // Both probes at once: the answer is wanted before the operator's first click.
  const [operator, admin] = await Promise.all([
    // Operator: CreateTaughtPoint with an empty name (INVALID_ARGUMENT if allowed).
    allowed(() => cell.createTaughtPoint({ pointId: "" })),
    // Admin: CreateWorkFrame with an empty frame id.
    allowed(() => cell.createWorkFrame({ frame: { frameId: "" } })),
  ]);
  if (!operator) return { role: Role.OBSERVER, source: "CreateTaughtPoint refused (PERMISSION_DENIED): observer" };
  if (!admin) return { role: Role.OPERATOR, source: "CreateWorkFrame refused (PERMISSION_DENIED): operator" };
  return { role: Role.ADMIN, source: "an admin's calls allowed (with authentication off every caller is admin)" };
}

/** GetRobotInfo, which every valid token may call: a bad token fails here as a LoginError. */
export async function checkLogin(): Promise<GetRobotInfoResponse> {
  try {
    return await robot.getRobotInfo({});
  } catch (error) {
    const e = describeError(error);
    if (e.code === Code.Unauthenticated || e.reason === ErrorReason.TOKEN_INVALID ||
        e.reason === ErrorReason.TOKEN_MISSING) {
      throw new LoginError(`${e.codeName}: ${e.message}`);
    }
    throw ConnectError.from(error);
  }
}
