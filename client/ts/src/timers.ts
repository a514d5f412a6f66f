// Timers of the background work (heartbeat, jog keep-alive) that neither
// keep a Node process alive on their own (like Python's daemon threads: a
// script that ends without releasing lets its lease lapse, and the server
// stops the robot) nor outlive an abort.

/** Resolves true after `ms`, or false as soon as `signal` aborts. */
export function sleep(ms: number, signal?: AbortSignal): Promise<boolean> {
  return new Promise((resolve) => {
    if (signal?.aborted) {
      resolve(false);
      return;
    }
    const onAbort = () => {
      clearTimeout(timer);
      resolve(false);
    };
    const timer = setTimeout(() => {
      signal?.removeEventListener("abort", onAbort);
      resolve(true);
    }, ms);
    unref(timer);
    signal?.addEventListener("abort", onAbort, { once: true });
  });
}

/** Node's Timeout.unref(); browsers' timers are numbers and need none. */
export function unref(timer: unknown): void {
  (timer as { unref?: () => void } | null)?.unref?.();
}

/** A monotonic clock in seconds (performance.now: Node and browsers). */
export function nowS(): number {
  return performance.now() / 1000;
}
