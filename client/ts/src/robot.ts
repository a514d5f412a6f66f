// The Robot helpers: the Python client's surface (client/python/d2delta)
// over any Transport (Connect from browsers and Node, gRPC from Node).
// Every call rejects with a D2DeltaError subclass (error_classes.ts).
//
//   const robot = new Robot(createTransport({ baseUrl: "http://127.0.0.1:8080" }));
//   const lease = await robot.lease("my-script");
//   await robot.enable();
//   await robot.moveLine(20, -155);      // waits until the motion ends
//   await lease.release();
import { createClient, Code, type Client, type Transport } from "@connectrpc/connect";
import type { MessageInitShape } from "@bufbuild/protobuf";
import {
  KinematicsService, type BatchForwardKinematicsResponse, type BatchInverseKinematicsResponse,
  type ForwardKinematicsResponse, type InverseKinematicsResponse,
} from "@d2delta/gen/d2delta/v1/kinematics_service_pb.js";
import {
  MotionOutcome, MotionService, type MotionStatus, type RobotState,
} from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { RobotService, type GetRobotInfoResponse } from "@d2delta/gen/d2delta/v1/robot_service_pb.js";
import type { WorkingModeSchema } from "@d2delta/gen/d2delta/v1/types_pb.js";
import { WorkspaceService } from "@d2delta/gen/d2delta/v1/workspace_service_pb.js";
import { DeadlineError, LeaseLostError, MotionFailedError, toD2DeltaError, typed } from "./error_classes.js";
import { JogSession, type JogOptions } from "./jog.js";
import { Lease, type LeaseOptions } from "./lease.js";
import {
  arcMove, stopCategory, toolPoint, type ArcOptions, type CartesianMoveOptions, type MoveOptions,
  type PathOptions, type Point, type StopCategoryNumber,
} from "./moves.js";
import { durationFromS, timeoutMsOf } from "./durations.js";
import { describeError } from "./errors.js";
import { nowS } from "./timers.js";

export interface IkOptions {
  /** Every working mode's solution, not only the configured one's. */
  allSolutions?: boolean;
  /** The elbows' working mode (unset: the configured one). */
  workingMode?: MessageInitShape<typeof WorkingModeSchema>;
}

export interface WaitOptions {
  /** How long to wait, s (default 3600). */
  timeoutS?: number;
  /** Reject with MotionFailedError unless the motion succeeded (default true). */
  check?: boolean;
  signal?: AbortSignal;
}

export interface WatchOptions {
  /** Time between states, s (default 0.01; at least 0.001). */
  intervalS?: number;
  /** The work frame of RobotState.tcp (unset: the robot frame). */
  frame?: string;
  /** Ends the iteration (no error). */
  signal?: AbortSignal;
}

const DEFAULT_WAIT_S = 3600;
/**
 * One WaitMotion long poll at most this long, s: HTTP clients and proxies
 * give up on an answer that takes minutes (Node's fetch after 300 s), so a
 * longer wait is a series of polls.
 */
const WAIT_POLL_S = 60;

export class Robot {
  readonly transport: Transport;
  /** The generated clients, for everything the helpers do not wrap. */
  readonly kinematics: Client<typeof KinematicsService>;
  readonly motion: Client<typeof MotionService>;
  readonly workspace: Client<typeof WorkspaceService>;
  readonly robot: Client<typeof RobotService>;
  #lease: Lease | null = null;

  constructor(transport: Transport) {
    this.transport = transport;
    this.kinematics = createClient(KinematicsService, transport);
    this.motion = createClient(MotionService, transport);
    this.workspace = createClient(WorkspaceService, transport);
    this.robot = createClient(RobotService, transport);
  }

  // --- information and kinematics -------------------------------------------
  info(): Promise<GetRobotInfoResponse> {
    return typed(this.robot.getRobotInfo({}));
  }

  /** Forward kinematics of the joint angles, rad: the configuration, within_limits, limit_violation. */
  fk(theta1Rad: number, theta4Rad: number): Promise<ForwardKinematicsResponse> {
    return typed(this.kinematics.forwardKinematics({ joints: { theta1Rad, theta4Rad } }));
  }

  /** Inverse kinematics of the tool point, mm (the configured working mode unless given). */
  ik(xMm: number, yMm: number, options: IkOptions = {}): Promise<InverseKinematicsResponse> {
    return typed(this.kinematics.inverseKinematics({ ...options, tool: { xMm, yMm } }));
  }

  /** FK of many joint pairs in one call; per-point statuses instead of errors. */
  batchFk(theta1Rad: ArrayLike<number>, theta4Rad: ArrayLike<number>): Promise<BatchForwardKinematicsResponse> {
    return typed(this.kinematics.batchForwardKinematics(
      { theta1Rad: Array.from(theta1Rad), theta4Rad: Array.from(theta4Rad) }));
  }

  /** IK of many points in one call; per-point statuses instead of errors. */
  batchIk(xMm: ArrayLike<number>, yMm: ArrayLike<number>): Promise<BatchInverseKinematicsResponse> {
    return typed(this.kinematics.batchInverseKinematics({ xMm: Array.from(xMm), yMm: Array.from(yMm) }));
  }

  // --- lease and power ------------------------------------------------------
  /**
   * Acquires the lease and starts its heartbeat; the calls of this Robot
   * that need a lease use it until it is released. Release it with
   * `await lease.release()` or `await using lease = await robot.lease(...)`.
   */
  async lease(holder: string, options: LeaseOptions = {}): Promise<Lease> {
    const lease = await Lease.acquire(this.motion, holder, options);
    this.#lease = lease;
    return lease;
  }

  /** The lease in use (null: none). */
  get currentLease(): Lease | null {
    if (this.#lease?.released) this.#lease = null;
    return this.#lease;
  }

  /** A call that needs the lease: LeaseLostError at once when it is lost, and a lapse it finds recorded. */
  async #leased<T>(call: (leaseId: string) => Promise<T>): Promise<T> {
    const lease = this.currentLease;
    const leaseId = lease ? lease.idForCall() : "";
    try {
      return await call(leaseId);
    } catch (error) {
      const e = toD2DeltaError(error);
      throw lease && e instanceof LeaseLostError ? lease.markLost(e) : e;
    }
  }

  /** Powers the drives (bumpless); resolves with the state once IDLE. */
  async enable(): Promise<RobotState | undefined> {
    return (await this.#leased((leaseId) => this.motion.enable({ leaseId }))).state;
  }

  /** Category 1 stop (no lease needed). */
  async disable(): Promise<void> {
    await typed(this.motion.disable({}));
  }

  async resetFaults(): Promise<RobotState | undefined> {
    return (await this.#leased((leaseId) => this.motion.resetFaults({ leaseId }))).state;
  }

  /** Stops now (no lease needed): category 0 (power off), 1 (stop, then off), 2 (stop and hold; default). */
  async stop(category: StopCategoryNumber = 2): Promise<void> {
    await typed(this.motion.stop({ category: stopCategory(category) }));
  }

  /** Speed override of programmed motions, 0-100 % (raising it needs the lease). */
  async setSpeedOverride(percent: number): Promise<number> {
    return (await this.#leased((leaseId) =>
      this.motion.setSpeedOverride({ leaseId, speedOverridePercent: percent }))).speedOverridePercent;
  }

  // --- moves ----------------------------------------------------------------
  async #move(start: (leaseId: string) => Promise<{ motion?: MotionStatus }>,
    options: MoveOptions): Promise<MotionStatus> {
    const started = (await this.#leased(start)).motion;
    if (!started) throw new TypeError("the server answered a move without its MotionStatus");
    if (options.wait === false) return started;
    return this.waitMotion(started.motionId, {
      ...(options.timeoutS === undefined ? {} : { timeoutS: options.timeoutS }),
      ...(options.signal ? { signal: options.signal } : {}),
    });
  }

  #common(options: MoveOptions) {
    return { limits: options.limits ?? {}, preempt: options.preempt ?? false, requestId: options.requestId ?? "" };
  }

  /** Synchronised joint move to (theta1, theta4), rad. */
  moveJoints(theta1Rad: number, theta4Rad: number, options: MoveOptions = {}): Promise<MotionStatus> {
    return this.#move((leaseId) => this.motion.moveJoints({
      leaseId, ...this.#common(options), move: { target: { theta1Rad, theta4Rad } },
    }), options);
  }

  /** Straight line of the tool centre point to (x, y), mm, in `frame` (unset: the robot frame). */
  moveLine(xMm: number, yMm: number, options: CartesianMoveOptions = {}): Promise<MotionStatus> {
    return this.#move((leaseId) => this.motion.moveLinear({
      leaseId, ...this.#common(options),
      move: { target: { xMm, yMm }, frame: options.frame ?? "", events: options.events ?? [] },
    }), options);
  }

  /** Arc about `center` [x, y] mm from where the tool is, by sweepRad or turns (radiusMm + startAngleRad: a circle as specified). */
  moveArc(center: Point, options: ArcOptions): Promise<MotionStatus> {
    return this.#move((leaseId) => this.motion.moveArc({
      leaseId, ...this.#common(options), move: arcMove(center, options),
    }), options);
  }

  /** Straight lines through `waypoints` [[x, y], ...] mm, corners rounded by blendMm. */
  movePath(waypoints: readonly Point[], options: PathOptions = {}): Promise<MotionStatus> {
    return this.#move((leaseId) => this.motion.movePath({
      leaseId, ...this.#common(options),
      move: { waypoints: waypoints.map(toolPoint), blendMm: options.blendMm ?? 0,
        frame: options.frame ?? "", events: options.events ?? [] },
    }), options);
  }

  /**
   * Waits until the motion ends; rejects with MotionFailedError unless it
   * succeeded (check: false resolves with the status whatever happened), with
   * DeadlineError when it has not ended within timeoutS.
   */
  async waitMotion(motionId: bigint, options: WaitOptions = {}): Promise<MotionStatus> {
    const timeoutS = options.timeoutS ?? DEFAULT_WAIT_S;
    const end = nowS() + timeoutS;
    for (;;) {
      const pollS = Math.min(WAIT_POLL_S, Math.max(end - nowS(), 0.001));
      let status: MotionStatus | undefined;
      try {
        status = (await this.motion.waitMotion({ motionId },
          { timeoutMs: timeoutMsOf(pollS), ...(options.signal ? { signal: options.signal } : {}) })).motion;
      } catch (error) {
        const e = toD2DeltaError(error);
        // The poll's deadline, not the caller's: poll again.
        if (e.code === Code.DeadlineExceeded && !options.signal?.aborted && nowS() < end) continue;
        if (e instanceof DeadlineError) {
          throw new DeadlineError({ ...describeError(e), message: `motion ${motionId} has not ended within timeoutS = ${timeoutS} s`,
            metadata: { ...e.metadata, motion_id: motionId.toString(), limit: String(timeoutS) },
            limit: String(timeoutS), cause: e });
        }
        throw e;
      }
      if (!status) throw new TypeError("the server answered WaitMotion without its MotionStatus");
      if (options.check !== false && status.outcome !== MotionOutcome.SUCCEEDED) {
        throw new MotionFailedError(status);
      }
      return status;
    }
  }

  // --- state and jog --------------------------------------------------------
  /** The RobotState now; `tcp` in work frame `frame` (unset: the robot frame). */
  async state(frame = ""): Promise<RobotState | undefined> {
    return (await typed(this.motion.getRobotState({ frame }))).state;
  }

  /** RobotState every intervalS until `signal` aborts (the iteration then just ends) or the loop breaks. */
  async *watchState(options: WatchOptions = {}): AsyncGenerator<RobotState, void, undefined> {
    const signal = options.signal;
    const stream = this.motion.streamState(
      { interval: durationFromS(options.intervalS ?? 0.01), frame: options.frame ?? "" },
      signal ? { signal } : {});
    try {
      for await (const message of stream) {
        if (message.state) yield message.state;
      }
    } catch (error) {
      if (signal?.aborted) return;
      throw toD2DeltaError(error);
    }
  }

  /** Starts a jog session (default Cartesian) under the current lease. */
  jog(options: JogOptions = {}): Promise<JogSession> {
    return this.#leased((leaseId) => JogSession.start(this.motion, leaseId, options));
  }
}
