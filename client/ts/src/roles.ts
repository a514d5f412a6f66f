// Who may call what, read from the protos' method option
// (d2delta.v1.minimum_role, access.proto): a client greys out what its
// token cannot do without a table of its own.
import { getOption, type DescMethod } from "@bufbuild/protobuf";
import { Role, minimum_role } from "@d2delta/gen/d2delta/v1/access_pb.js";

export function minimumRole(method: DescMethod): Role {
  return getOption(method, minimum_role);
}

/** Whether a caller of `role` may call `method`. */
export function mayCall(role: Role, method: DescMethod): boolean {
  return role >= minimumRole(method);
}

export function roleName(role: Role): string {
  switch (role) {
    case Role.OBSERVER: return "observer";
    case Role.OPERATOR: return "operator";
    case Role.ADMIN: return "admin";
    default: return "unknown";
  }
}
