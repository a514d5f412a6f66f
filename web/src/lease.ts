// This tab's motion lease: acquired and released by the operator, renewed
// every ttl/4. Background tabs have their timers throttled (to 1 s, or
// less often after minutes), so the state stream's messages renew it too
// when a renewal is due: the stream keeps flowing in a hidden tab. If this
// tab dies, the lease lapses within its ttl and the server stops the
// robot (docs/motion.md).
import { durationFromMs, durationMs } from "@bufbuild/protobuf/wkt";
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
    if (store.lease?.leaseId === lease.leaseId) {
      showError("RenewLease (the lease is lost)", error);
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
