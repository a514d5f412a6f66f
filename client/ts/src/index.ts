// @d2delta/client: d2deltad from TypeScript, in browsers and Node 20+.
// The messages and service descriptors are generated from proto/d2delta/v1
// (scripts/gen-ts.sh); the Robot helpers (lease with heartbeat, moves that
// wait, the state stream, the jog session) mirror the Python client; every
// error is a D2DeltaError subclass named by the API's error reason. This
// entry point is browser-safe (Connect over fetch); @d2delta/client/node
// adds gRPC and the environment's defaults.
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
export * from "./error_classes.js";
export * from "./roles.js";
export * from "./robot.js";
// The heartbeat's Lease shadows the generated message of that name, which
// stays reachable as LeaseMessage (and LeaseSchema).
export { Lease, type LeaseOptions } from "./lease.js";
export { type Lease as LeaseMessage } from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
export * from "./jog.js";
export * from "./moves.js";
export * from "./durations.js";
