// The motion lease with its heartbeat, as the Python client's (Lease in
// client/python/d2delta/_motion.py): renew every ttl/3; a renewal that times
// out or finds the server unavailable is tried again, each try with all the
// time the lease has left, until the lease would have lapsed (counted from
// when the last successful renewal was sent, never later than the server's
// own count), so that one slow call on a loaded machine does not lose it.
// Only the lease's own reasons (lapsed, taken over, unknown) and refused
// credentials end the heartbeat at once: anything else (a timeout, a
// restarting proxy, an overloaded server) is tried again likewise. A lost
// lease is reported through onLost and makes the next call that uses it
// reject with LeaseLostError.
import { Code, type Client } from "@connectrpc/connect";
import { ErrorReason } from "@d2delta/gen/d2delta/v1/error_reason_pb.js";
import type { MotionService } from "@d2delta/gen/d2delta/v1/motion_service_pb.js";
import { type D2DeltaError, LeaseLostError, toD2DeltaError, typed } from "./error_classes.js";
import { describeError } from "./errors.js";
import { durationFromS, secondsOf, timeoutMsOf } from "./durations.js";
import { nowS, sleep } from "./timers.js";

export interface LeaseOptions {
  /** Time to live, s (unset: the server's motion.lease_ttl, 0.5 s by default; at most 60). */
  ttlS?: number;
  /** Called once when the heartbeat loses the lease (or a call finds it lapsed or taken). */
  onLost?: (error: LeaseLostError) => void;
  /** TakeOverLease instead of AcquireLease (admin role; audited). */
  takeOver?: boolean;
}

/** A retry pause of the heartbeat after a timed-out or unavailable renewal, s. */
const RETRY_PAUSE_S = 0.01;
/** The shortest timeout a renewal try gets, s. */
const MIN_TRY_S = 0.05;
/** Reasons of a renewal that no retry can change: the lease is gone or was never this one. */
const LEASE_GONE: ReadonlySet<ErrorReason> = new Set([ErrorReason.LEASE_EXPIRED, ErrorReason.LEASE_TAKEN,
  ErrorReason.UNKNOWN_ID, ErrorReason.LEASE_REQUIRED]);
/** Codes of refused credentials: retrying with the same token cannot succeed. */
const CREDENTIALS_REFUSED: ReadonlySet<Code> = new Set([Code.Unauthenticated, Code.PermissionDenied]);

function endsHeartbeatAtOnce(e: D2DeltaError): boolean {
  return LEASE_GONE.has(e.reason) || CREDENTIALS_REFUSED.has(e.code);
}

export class Lease {
  readonly leaseId: string;
  readonly holder: string;
  /** The time to live the server granted, s. */
  readonly ttlS: number;
  /** TakeOverLease: from whom (empty: nobody held it). */
  readonly previousHolder: string;
  /** Successful renewals so far. */
  renewals = 0;
  /** Renewals that failed and were tried again (a timeout, an unavailable or overloaded server). */
  renewalRetries = 0;
  /** Set once the lease is lost; every call that uses it then rejects with it. */
  lost: LeaseLostError | null = null;
  readonly #motion: Client<typeof MotionService>;
  readonly #onLost: ((error: LeaseLostError) => void) | undefined;
  readonly #stop = new AbortController();
  readonly #heartbeat: Promise<void>;
  #released = false;

  /** Acquires (or takes over) the lease and starts its heartbeat. */
  static async acquire(motion: Client<typeof MotionService>, holder: string,
    options: LeaseOptions = {}): Promise<Lease> {
    const ttl = options.ttlS === undefined ? undefined : durationFromS(options.ttlS);
    // The lease's life is counted from before the request is sent: the
    // server grants it somewhere between then and the answer, so this
    // count never ends later than the server's.
    const sentAt = nowS();
    if (options.takeOver) {
      const r = await typed(motion.takeOverLease({ holder, ttl }));
      return new Lease(motion, r.lease?.leaseId ?? "", holder, secondsOf(r.lease?.ttl, 0),
        r.previousHolder, options.onLost, sentAt);
    }
    const r = await typed(motion.acquireLease({ holder, ttl }));
    return new Lease(motion, r.lease?.leaseId ?? "", holder, secondsOf(r.lease?.ttl, 0),
      "", options.onLost, sentAt);
  }

  private constructor(motion: Client<typeof MotionService>, leaseId: string, holder: string,
    ttlS: number, previousHolder: string, onLost: ((error: LeaseLostError) => void) | undefined,
    acquireSentAt: number) {
    this.#motion = motion;
    this.leaseId = leaseId;
    this.holder = holder;
    this.ttlS = ttlS;
    this.previousHolder = previousHolder;
    this.#onLost = onLost;
    this.#heartbeat = this.#beat(acquireSentAt);
  }

  async #beat(renewedAt: number): Promise<void> {
    const signal = this.#stop.signal;
    while (await sleep((this.ttlS / 3) * 1000, signal)) {
      let sent = nowS();
      for (;;) {
        const left = renewedAt + this.ttlS - nowS();
        try {
          await this.#motion.renewLease({ leaseId: this.leaseId },
            { timeoutMs: timeoutMsOf(Math.max(left, MIN_TRY_S)), signal });
          renewedAt = sent;
          this.renewals++;
          break;
        } catch (error) {
          if (signal.aborted) return;
          const e = toD2DeltaError(error);
          if (endsHeartbeatAtOnce(e)) {
            this.markLost(e);
            return;
          }
          if (nowS() >= renewedAt + this.ttlS) {
            this.markLost(e, { lapsed: true });
            return;
          }
          this.renewalRetries++;
          if (!(await sleep(RETRY_PAUSE_S * 1000, signal))) return;
        }
        sent = nowS();
      }
    }
  }

  /**
   * Records the loss (the heartbeat's, or a call's that found the lease
   * lapsed or taken), stops the heartbeat and tells onLost, once. The
   * LeaseLostError keeps the server's reason and facts (LEASE_TAKEN and the
   * new holder); `lapsed`: no renewal was answered within the time to live,
   * which the client saw itself, so the reason is LEASE_EXPIRED (the server
   * counts the same lapse) and the last try's error is only its `cause`.
   */
  markLost(cause: unknown, { lapsed = false } = {}): LeaseLostError {
    if (this.lost) return this.lost;
    const d = toD2DeltaError(cause);
    const lease = `lease ${this.leaseId} of ${this.holder} (ttl ${this.ttlS} s) lost`;
    this.lost = new LeaseLostError(lapsed
      ? { ...describeError(d), reason: ErrorReason.LEASE_EXPIRED, reasonName: "LEASE_EXPIRED",
        message: `${lease}: no renewal was answered within its time to live (last try: ${d.codeName}: ${d.rawMessage})`,
        metadata: { lease_id: this.leaseId, holder: this.holder }, badFields: [], field: "", value: "", limit: "",
        cause: d }
      : { ...describeError(d), message: `${lease}: ${d.rawMessage}`, cause: d });
    this.#stop.abort();
    if (!this.#released) this.#tellOnLost(this.lost);
    return this.lost;
  }

  /**
   * onLost is the application's code: an exception of it must neither
   * reject the heartbeat (an unhandled rejection ends a Node process) nor
   * replace the LeaseLostError a call rejects with, so it is reported and
   * otherwise ignored.
   */
  #tellOnLost(error: LeaseLostError): void {
    const report = (e: unknown) => console.error(
      `@d2delta/client: onLost of lease ${this.leaseId} (${this.holder}) threw:`, e);
    try {
      const result: unknown = this.#onLost?.(error);
      // An async onLost rejects instead of throwing.
      if (result instanceof Promise) result.catch(report);
    } catch (e) {
      report(e);
    }
  }

  /** Whether release() was called (the Robot then sends no lease id). */
  get released(): boolean {
    return this.#released;
  }

  /** The lease id for a call, or the LeaseLostError once it is lost. */
  idForCall(): string {
    if (this.lost) throw this.lost;
    return this.leaseId;
  }

  /** Stops the heartbeat and releases the lease (which stops a running motion); never rejects. */
  async release(): Promise<void> {
    if (this.#released) return;
    this.#released = true;
    this.#stop.abort();
    await this.#heartbeat;
    if (this.lost) return;  // lapsed or taken: nothing to release
    try {
      await this.#motion.releaseLease({ leaseId: this.leaseId }, { timeoutMs: 5000 });
    } catch {
      // Already lapsed: the server has stopped whatever ran under it.
    }
  }

  async [Symbol.asyncDispose](): Promise<void> {
    await this.release();
  }
}
