// The tab's one long-lived call: StreamState. Browsers share 6 HTTP/1.1
// connections per host among all tabs, so every other panel polls by unary
// calls. Reconnects with exponential back-off (0.25 s to 5 s) after an
// error, and after 2 s of silence (a stalled connection that never errs).
import { durationFromMs, timestampMs } from "@bufbuild/protobuf/wkt";
import { formatError, type RobotState } from "@d2delta/client";
import { motion } from "./api.js";
import { metrics } from "./metrics.js";
import { store, type Connection } from "./store.js";

const INTERVAL_MS = 20;  // 50 Hz: above the 30 Hz the live view draws at least
const SILENCE_MS = 2000;
const BACKOFF_MIN_MS = 250;
const BACKOFF_MAX_MS = 5000;

type StateListener = (state: RobotState) => void;
const listeners: StateListener[] = [];

export function onState(listener: StateListener): void {
  listeners.push(listener);
}

function setConnection(c: Connection, detail: string): void {
  if (store.connection === c && store.connectionDetail === detail) return;
  store.connection = c;
  store.connectionDetail = detail;
  store.emit("connection");
}

const sleep = (ms: number) => new Promise<void>((r) => setTimeout(r, ms));

export let reconnects = 0;
// Each run has its number; a run whose number is no longer the latest ends.
let generation = 0;
let current: AbortController | undefined;

/** Ends the stream (a failed login); runStateStream starts it again. */
export function stopStateStream(): void {
  generation++;
  current?.abort(new Error("stopped"));
}

export async function runStateStream(): Promise<void> {
  stopStateStream();
  const gen = generation;
  let backoff = BACKOFF_MIN_MS;
  while (gen === generation) {
    const abort = new AbortController();
    current = abort;
    let last = performance.now();
    const watchdog = window.setInterval(() => {
      if (performance.now() - last > SILENCE_MS) abort.abort(new Error("no state for 2 s"));
    }, 500);
    try {
      setConnection(store.connection === "live" ? "reconnecting" : store.connection, "");
      for await (const r of motion.streamState(
          { interval: durationFromMs(INTERVAL_MS) }, { signal: abort.signal })) {
        last = performance.now();
        if (gen !== generation) break;
        if (!r.state) continue;
        if (r.state.time && metrics.arrivalLatenciesMs.length < 20000) {
          metrics.arrivalLatenciesMs.push(Date.now() - timestampMs(r.state.time));
        }
        backoff = BACKOFF_MIN_MS;
        setConnection("live", "");
        store.state = r.state;
        for (const l of listeners) l(r.state);
        store.emit("state");
      }
      // The server ended the stream (shutting down): reconnect at once.
      setConnection("reconnecting", "stream ended by the server");
    } catch (error) {
      setConnection("reconnecting", formatError(abort.signal.aborted ? abort.signal.reason : error));
    } finally {
      clearInterval(watchdog);
    }
    if (gen !== generation) break;
    reconnects++;
    await sleep(backoff);
    backoff = Math.min(backoff * 2, BACKOFF_MAX_MS);
  }
}
