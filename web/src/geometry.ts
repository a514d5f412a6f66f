// The mechanism's points from the geometry and the measured joints, in the
// project's frame (docs/kinematics.md; mm): origin at the middle of the
// base AB, +x from A to B, +y up, the workspace below (y < 0). theta1 at A
// from -x, theta4 at B from +x, both positive clockwise; the kinematics
// adds the calibrated offsets to the joint angles the backend reports.
// The tool point o comes from the server's FK (RobotState.tool), so the
// drawing never disagrees with the controller about where the tool is.
import type { Geometry, JointAngles, ToolPoint } from "@d2delta/client";

export interface P { x: number; y: number }

export interface Linkage {
  a: P; b: P;            // base joints
  f: P; c: P;            // elbows (ends of the proximal arms)
  e: P; d: P;            // ends of the end-effector bar
  o: P;                  // the tool point, middle of ED
}

export function linkage(g: Geometry, joints: JointAngles, tool: ToolPoint): Linkage {
  const l1 = g.l1Mm ?? 0, l4 = g.l4Mm ?? 0, l5 = g.l5Mm ?? 0, l6 = g.l6Mm ?? 0;
  const t1 = joints.theta1Rad + (g.theta1OffsetRad ?? 0);
  const t4 = joints.theta4Rad + (g.theta4OffsetRad ?? 0);
  const a = { x: -l5 / 2, y: 0 };
  const b = { x: l5 / 2, y: 0 };
  const o = { x: tool.xMm, y: tool.yMm };
  return {
    a, b, o,
    f: { x: a.x - l1 * Math.cos(t1), y: a.y + l1 * Math.sin(t1) },
    c: { x: b.x + l4 * Math.cos(t4), y: b.y - l4 * Math.sin(t4) },
    e: { x: o.x - l6 / 2, y: o.y },
    d: { x: o.x + l6 / 2, y: o.y },
  };
}

export function bounds(points: readonly P[]): { x0: number; x1: number; y0: number; y1: number } {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const p of points) {
    x0 = Math.min(x0, p.x); x1 = Math.max(x1, p.x);
    y0 = Math.min(y0, p.y); y1 = Math.max(y1, p.y);
  }
  return { x0, x1, y0, y1 };
}

export const toP = (t: ToolPoint): P => ({ x: t.xMm, y: t.yMm });
