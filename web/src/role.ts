// The caller's role, as GetRobotInfo names it (caller_role): the HMI
// disables what the role may not do, with the reason.
import { Code, ConnectError } from "@connectrpc/connect";
import { ErrorReason, Role, describeError, type GetRobotInfoResponse } from "@d2delta/client";
import { robot } from "./api.js";

export class LoginError extends Error {}

export interface RoleAnswer {
  role: Role;
  source: string;
}

/** The caller's role from GetRobotInfo's answer. */
export function roleOf(info: GetRobotInfoResponse): RoleAnswer {
  const who = info.authenticationEnabled ? `token "${info.callerName}"` : "authentication off";
  return { role: info.callerRole, source: `GetRobotInfo: ${who}` };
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
