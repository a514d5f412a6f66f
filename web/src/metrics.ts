// What the browser test reads from the page (window.__d2hmi): the first
// live frame's time, state-to-screen latencies, the jog and lease ids.
// Measured, never gated (docs/dev/testing.md).
export interface HmiMetrics {
  /** performance.now() (ms since navigation) when the first state was drawn. */
  firstFrameMs: number | null;
  /** Date.now() at drawing minus the state's time, per drawn state, ms. */
  latenciesMs: number[];
  /** Date.now() on arrival minus the state's time, per streamed state, ms. */
  arrivalLatenciesMs: number[];
  framesDrawn: number;
  statesDrawn: number;
  jogId: string;
  leaseId: string;
  jogEndReason: string;
}

export const metrics: HmiMetrics = {
  firstFrameMs: null, latenciesMs: [], arrivalLatenciesMs: [], framesDrawn: 0, statesDrawn: 0,
  jogId: "", leaseId: "", jogEndReason: "",
};

(window as unknown as { __d2hmi: HmiMetrics }).__d2hmi = metrics;
