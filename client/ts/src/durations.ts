// google.protobuf.Duration from and to seconds, the unit of every option
// of the helpers (ttlS, intervalS, timeoutS: as the Python client's).
import { durationFromMs, durationMs, type Duration } from "@bufbuild/protobuf/wkt";

export function durationFromS(seconds: number): Duration {
  return durationFromMs(seconds * 1000);
}

/** Seconds of a Duration; `fallback` when the message has none. */
export function secondsOf(duration: Duration | undefined, fallback: number): number {
  return duration ? durationMs(duration) / 1000 : fallback;
}

/** A call's timeoutMs from seconds: whole milliseconds (Connect-Timeout-Ms must be an integer), at least 1. */
export function timeoutMsOf(seconds: number): number {
  return Math.max(1, Math.ceil(seconds * 1000));
}
