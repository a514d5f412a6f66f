// The move requests of the Robot helpers: targets as numbers (mm, rad) like
// the Python client's, everything else of the protos passed through.
import type { MessageInitShape } from "@bufbuild/protobuf";
import type {
  ArcMoveSchema, MotionLimitsSchema, OutputEventSchema,
} from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { StopCategory } from "@d2delta/gen/d2delta/v1/motion_service_pb.js";

export type MotionLimitsInit = MessageInitShape<typeof MotionLimitsSchema>;
export type OutputEventInit = MessageInitShape<typeof OutputEventSchema>;

/** [x_mm, y_mm]. */
export type Point = readonly [number, number];

export interface MoveOptions {
  /** Wait until the motion ends (default true) and reject with MotionFailedError unless it succeeded. */
  wait?: boolean;
  /** Replace a running motion. */
  preempt?: boolean;
  /** A retry with the same id gets the first call's motion and never moves again (docs/api.md "Retries"). */
  requestId?: string;
  /** Per-motion limits, at most the configured ones (unset: the configured ones). */
  limits?: MotionLimitsInit;
  /** How long to wait for the end, s (default 3600). */
  timeoutS?: number;
  /** Aborts the wait (not the motion: stop() does that). */
  signal?: AbortSignal;
}

export interface CartesianMoveOptions extends MoveOptions {
  /** The work frame of the target (unset: the robot frame). */
  frame?: string;
  /** Digital outputs set when the path passes an arc length or waypoint (docs/operating.md). */
  events?: OutputEventInit[];
}

export interface ArcOptions extends CartesianMoveOptions {
  /** Signed sweep, rad (counter-clockwise positive); or turns. */
  sweepRad?: number;
  turns?: number;
  /** A circle as specified: radius and start angle must describe where the tool is. */
  radiusMm?: number;
  startAngleRad?: number;
}

export interface PathOptions extends CartesianMoveOptions {
  /** Inner corners rounded by this, mm (0: sharp corners, where the motion stops). */
  blendMm?: number;
}

export const toolPoint = ([xMm, yMm]: Point) => ({ xMm, yMm });

export function arcMove(center: Point, o: ArcOptions): MessageInitShape<typeof ArcMoveSchema> {
  return {
    center: toolPoint(center), sweepRad: o.sweepRad ?? 0, turns: o.turns ?? 0,
    radiusMm: o.radiusMm, startAngleRad: o.startAngleRad, frame: o.frame ?? "",
    events: o.events ?? [],
  };
}

/** IEC 60204-1 stop category 0, 1 or 2 as the StopCategory named by what it does. */
export type StopCategoryNumber = 0 | 1 | 2;

export function stopCategory(category: StopCategoryNumber): StopCategory {
  const byNumber = {
    0: StopCategory.IMMEDIATE_POWER_OFF,
    1: StopCategory.CONTROLLED_POWER_OFF,
    2: StopCategory.CONTROLLED_HOLD,
  } as const;
  const value = byNumber[category];
  if (value === undefined) {
    throw new RangeError(`stop category = ${String(category)} must be 0, 1 or 2 (IEC 60204-1)`);
  }
  return value;
}
