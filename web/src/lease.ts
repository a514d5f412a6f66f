// This tab's motion lease: acquired and released by the operator, renewed
// every ttl/4. Background tabs have their timers throttled (to 1 s, or
// less often after minutes), so the state stream's messages renew it too
// when a renewal is due: the stream keeps flowing in a hidden tab. If this
// tab dies, the lease lapses within its ttl and the server stops the
// robot (docs/motion.md).
import { durationFromMs, durationMs } from "@bufbuild/protobuf/wkt";
import { describeError } from "@d2delta/client";
import { motion } from "./api.js";
import { info, showError } from "./messages.js";
import { store } from "./store.js";

const TTL_MS = 2000;
let timer: number | undefined;
let lastRenew = 0;
let renewing = false;

/** "hmi-xxxx@host": one name per tab, so that the operator sees which tab holds it. */
export const holderName = `hmi-${Math.random().toString(16).slice(2, 6)}@${location.hostname || "browser"}`;

function ttlMs(): number {
  const ttl = store.lease?.ttl;
  return ttl ? durationMs(ttl) : TTL_MS;
}

async function renew(): Promise<void> {
  const lease = store.lease;
  if (!lease || renewing) return;
  renewing = true;
  try {
    const r = await motion.renewLease({ leaseId: lease.leaseId }, { timeoutMs: ttlMs() });
    if (store.lease?.leaseId === lease.leaseId && r.lease) store.lease = r.lease;
    lastRenew = performance.now();
  } catch (error) {
    // The server's answer (a reason: LEASE_EXPIRED, LEASE_TAKEN, ...) ends
    // the lease; a renewal that did not get through (the network) is tried
    // again until the lease's time to live has passed since the last good
    // one: then the server has let it lapse and stopped the robot.
    const answered = describeError(error).reasonName !== "";
    const lapsed = performance.now() - lastRenew > ttlMs();
    if (store.lease?.leaseId === lease.leaseId && (answered || lapsed)) {
      showError(answered ? "RenewLease (the lease is lost)" : "RenewLease (no answer within the lease's time to live: it has lapsed)", error);
      drop();
    }
  } finally {
    renewing = false;
  }
}

function drop(): void {
  if (timer !== undefined) clearInterval(timer);
  timer = undefined;
  store.lease = null;
  store.emit("lease");
}

export async function acquire(): Promise<void> {
  const r = await motion.acquireLease({ holder: holderName, ttl: durationFromMs(TTL_MS) });
  if (!r.lease) throw new Error("AcquireLease answered no lease");
  store.lease = r.lease;
  lastRenew = performance.now();
  timer = window.setInterval(() => void renew(), ttlMs() / 4);
  store.emit("lease");
  info(`lease acquired as ${r.lease.holder} (ttl ${ttlMs()} ms)`);
}

export async function release(): Promise<void> {
  const lease = store.lease;
  if (!lease) return;
  drop();
  await motion.releaseLease({ leaseId: lease.leaseId });
  info("lease released");
}

/** Called for each state message: renews when a renewal is due and the timer is late. */
export function onStateTick(): void {
  if (store.lease && performance.now() - lastRenew > ttlMs() / 3) void renew();
}

/** The lease id, or "" (the server then answers LEASE_REQUIRED, which the operator sees). */
export function leaseId(): string {
  return store.lease?.leaseId ?? "";
}
