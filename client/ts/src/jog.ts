// A jog session on the unary StartJog / UpdateJog / EndJog calls (what the
// HMI uses; docs/operating.md "Jogging"): the robot moves only while the
// session is fed. A keep-alive timer sends the current fractions every
// quarter of the server's deadman timeout (at most 50 ms, like the HMI and
// the Python client's 50 ms), one call at a time. The timer runs on the
// event loop: a blocked loop or a dead process lets the server's deadman
// (200 ms by default) brake the robot, but a process that runs on without
// calling end() keeps it jogging (hence end() in finally, or await using).
// Fractions are of the jog limits, each in [-1, 1]: Cartesian mode (the
// default, as d2ctl's) x and y of the tool in the work frame; joint mode
// theta1 and theta4.
import { Code, type Client } from "@connectrpc/connect";
import { ErrorReason } from "@d2delta/gen/d2delta/v1/error_reason_pb.js";
import {
  JogMode, type EndJogResponse, type MotionService, type UpdateJogResponse,
} from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { type D2DeltaError, StateError, toD2DeltaError, typed } from "./error_classes.js";
import { codeName } from "./errors.js";
import { secondsOf } from "./durations.js";
import { unref } from "./timers.js";

export type JogModeName = "cartesian" | "joint";

export interface JogOptions {
  /** Default "cartesian" (as d2ctl jog). */
  mode?: JogModeName;
  /** Cartesian mode: the work frame whose x and y the fractions mean (unset: the robot frame). */
  frame?: string;
  /** The first command (default [0, 0]: at rest). */
  fractions?: readonly [number, number];
  /** Keep-alive period, ms (default a quarter of the deadman timeout, 10 to 50 ms). */
  periodMs?: number;
}

const MODES: Record<JogModeName, JogMode> = { cartesian: JogMode.CARTESIAN, joint: JogMode.JOINT };
/** Deadman timeout assumed when the server names none, s (the default motion.jog.timeout). */
const DEFAULT_DEADMAN_S = 0.2;
/** Timeout of one UpdateJog, ms: a slow answer must not pile calls up. */
const UPDATE_TIMEOUT_MS = 1000;

export function jogMode(mode: JogModeName): JogMode {
  const m = MODES[mode];
  if (m === undefined) {
    throw new RangeError(`jog mode = ${JSON.stringify(mode)} must be one of ${Object.keys(MODES).join(", ")}`);
  }
  return m;
}

/** What set() rejects with after end(): the session can no longer move the robot. */
function jogEndedError(jogId: bigint): StateError {
  return new StateError({
    code: Code.FailedPrecondition, codeName: codeName(Code.FailedPrecondition),
    message: `jog ${jogId} has ended (end() was called); start another with robot.jog()`,
    reason: ErrorReason.UNSPECIFIED, reasonName: "", metadata: { jog_id: jogId.toString() },
    badFields: [], field: "", value: "", limit: "", cause: undefined,
  });
}

export class JogSession {
  readonly jogId: bigint;
  /** The server's deadman timeout, s. */
  readonly deadmanTimeoutS: number;
  readonly periodMs: number;
  /** UpdateJog calls answered so far (the keep-alives and set()'s). */
  updates = 0;
  /** Why the session ended on its own (deadman, stop, lease lapse, fault); set() then rejects with it. */
  error: D2DeltaError | null = null;
  /** The last UpdateJog answer: `limit` names the edge the jog is held at. */
  last: UpdateJogResponse | null = null;
  readonly #motion: Client<typeof MotionService>;
  readonly #leaseId: string;
  #fractions: [number, number];
  #timer: ReturnType<typeof setInterval> | undefined;
  #inFlight: Promise<void> | null = null;

  static async start(motion: Client<typeof MotionService>, leaseId: string,
    options: JogOptions = {}): Promise<JogSession> {
    const [a1, a2] = options.fractions ?? [0, 0];
    const r = await typed(motion.startJog({
      leaseId, mode: jogMode(options.mode ?? "cartesian"), frame: options.frame ?? "",
      axis1Fraction: a1, axis2Fraction: a2,
    }));
    return new JogSession(motion, leaseId, r.jogId, secondsOf(r.deadmanTimeout, DEFAULT_DEADMAN_S),
      [a1, a2], options.periodMs);
  }

  private constructor(motion: Client<typeof MotionService>, leaseId: string, jogId: bigint,
    deadmanTimeoutS: number, fractions: [number, number], periodMs: number | undefined) {
    this.#motion = motion;
    this.#leaseId = leaseId;
    this.jogId = jogId;
    this.deadmanTimeoutS = deadmanTimeoutS;
    this.#fractions = fractions;
    this.periodMs = periodMs ?? Math.max(10, Math.min(50, (deadmanTimeoutS * 1000) / 4));
    this.#timer = setInterval(() => void this.#keepAlive(), this.periodMs);
    unref(this.#timer);
  }

  get running(): boolean {
    return this.#timer !== undefined;
  }

  /** One UpdateJog at a time; a tick that finds one in flight skips (the next sends the latest fractions). */
  #keepAlive(): Promise<void> {
    if (this.#inFlight) return this.#inFlight;
    const [a1, a2] = this.#fractions;
    this.#inFlight = this.#motion.updateJog(
      { leaseId: this.#leaseId, jogId: this.jogId, axis1Fraction: a1, axis2Fraction: a2 },
      { timeoutMs: UPDATE_TIMEOUT_MS })
      .then((r) => {
        this.last = r;
        this.updates++;
      }, (error: unknown) => {
        if (this.running) {
          this.error = toD2DeltaError(error);
          this.#stopTimer();
        }
      })
      .finally(() => { this.#inFlight = null; });
    return this.#inFlight;
  }

  /**
   * The wanted velocity of both axes as fractions of the jog limit; sent at
   * once. Rejects with the error that ended the session, or with StateError
   * once end() was called (also while this call waited): the last answer
   * would be stale.
   */
  async set(axis1Fraction: number, axis2Fraction: number): Promise<UpdateJogResponse | null> {
    this.#throwUnlessRunning();
    this.#fractions = [axis1Fraction, axis2Fraction];
    await this.#inFlight;  // then this command, not an older one, goes next
    this.#throwUnlessRunning();
    await this.#keepAlive();
    this.#throwUnlessRunning();
    return this.last;
  }

  #throwUnlessRunning(): void {
    if (this.error) throw this.error;
    if (!this.running) throw jogEndedError(this.jogId);
  }

  /** Brakes to rest; the session stays open. */
  stop(): Promise<UpdateJogResponse | null> {
    return this.set(0, 0);
  }

  #stopTimer(): void {
    clearInterval(this.#timer);
    this.#timer = undefined;
  }

  /** Brakes to rest and ends the session; the summary says how it ended (also after the deadman ended it). */
  async end(): Promise<EndJogResponse> {
    this.#stopTimer();
    await this.#inFlight;
    return typed(this.#motion.endJog({ leaseId: this.#leaseId, jogId: this.jogId }));
  }

  async [Symbol.asyncDispose](): Promise<void> {
    if (this.running) await this.end();
  }
}
