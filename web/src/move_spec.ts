// A move as the operator filled it in, as the protos' messages: the same
// spec is planned (PlanMotion, the preview) and executed (Move*), so that
// what is shown is what runs.
import type { MessageInitShape } from "@bufbuild/protobuf";
import type {
  ArcMoveSchema, JointMoveSchema, LinearMoveSchema, MotionLimitsSchema, PathMoveSchema,
  PlanMotionRequestSchema,
} from "@d2delta/client";
import { durationFromMs } from "@bufbuild/protobuf/wkt";
import { motion } from "./api.js";

export type MoveSpec =
  | { kind: "linear"; move: MessageInitShape<typeof LinearMoveSchema> }
  | { kind: "arc"; move: MessageInitShape<typeof ArcMoveSchema> }
  | { kind: "path"; move: MessageInitShape<typeof PathMoveSchema> }
  | { kind: "joints"; move: MessageInitShape<typeof JointMoveSchema> };

export interface Planned {
  spec: MoveSpec;
  limits: MessageInitShape<typeof MotionLimitsSchema>;
  /** In words, for the preview's label and the log. */
  label: string;
}

type PlanInit = MessageInitShape<typeof PlanMotionRequestSchema>;

export function planRequest(p: Planned, sampleMs = 10): PlanInit {
  const base = { limits: p.limits, sampleInterval: durationFromMs(sampleMs) };
  switch (p.spec.kind) {
    case "linear": return { ...base, move: { case: "linear", value: p.spec.move } };
    case "arc": return { ...base, move: { case: "arc", value: p.spec.move } };
    case "path": return { ...base, move: { case: "path", value: p.spec.move } };
    case "joints": return { ...base, move: { case: "joints", value: p.spec.move } };
  }
}

/** Starts the move; answers its motion id. */
export async function execute(p: Planned, leaseId: string): Promise<bigint> {
  // A request id makes a retried click harmless (docs/api.md "Retries").
  const requestId = crypto.randomUUID();
  const common = { leaseId, limits: p.limits, requestId };
  let r;
  switch (p.spec.kind) {
    case "linear": r = await motion.moveLinear({ ...common, move: p.spec.move }); break;
    case "arc": r = await motion.moveArc({ ...common, move: p.spec.move }); break;
    case "path": r = await motion.movePath({ ...common, move: p.spec.move }); break;
    case "joints": r = await motion.moveJoints({ ...common, move: p.spec.move }); break;
  }
  if (!r.motion) throw new Error("the move answered no motion");
  return r.motion.motionId;
}
