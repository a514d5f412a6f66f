// @d2delta/client: d2deltad over the Connect protocol from TypeScript
// (browsers, Node 18+). The messages and service descriptors are generated
// from proto/d2delta/v1 (scripts/gen-ts.sh); use them with
// createClient(Service, createTransport({...})) from @connectrpc/connect.
export * from "@d2delta/gen/d2delta/v1/access_pb.js";
export * from "@d2delta/gen/d2delta/v1/error_reason_pb.js";
export * from "@d2delta/gen/d2delta/v1/types_pb.js";
export * from "@d2delta/gen/d2delta/v1/robot_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/kinematics_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/workspace_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/debug_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/calibration_service_pb.js";
export * from "@d2delta/gen/d2delta/v1/cell_service_pb.js";
export {
  type ErrorInfo,
  ErrorInfoSchema,
  type BadRequest,
  BadRequestSchema,
} from "@d2delta/gen/google/rpc/error_details_pb.js";
export { type Status, StatusSchema } from "@d2delta/gen/google/rpc/status_pb.js";
export * from "./transport.js";
export * from "./errors.js";
export * from "./roles.js";
