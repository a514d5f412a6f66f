// What a browser's state stream costs against a gRPC one, in the same run
// (issue 18): the server's CPU per stream (d2deltad's utime + stime from
// /proc over a window, less the same window without streams) and the
// latency from a state's time to its arrival (gRPC, in Node) and to the
// frame that drew it (Chromium). Reported as ratios, never gated: only that
// every stream delivered states is checked.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { existsSync, readFileSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { sleep, startServer } from "./server.mjs";

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
const BUILD = resolve(process.env.D2DELTA_BUILD_DIR ?? join(ROOT, "build"));
const D2DELTAD = process.env.D2DELTA_D2DELTAD ?? join(BUILD, "bin", "d2deltad");
const WEB = join(BUILD, "web");
// @d2delta/client's Node entry (the build's d2delta_ts_package target): its gRPC transport.
const CLIENT = join(BUILD, "ts", "package", "dist", "node.js");
const CHROMIUM = process.env.D2DELTA_CHROMIUM ?? "/usr/bin/chromium";
const STREAMS = 4;
const WINDOW_MS = 4000;

const missing = [[CHROMIUM, "chromium"], [D2DELTAD, "d2deltad (the build)"], [join(WEB, "index.html"), "the HMI bundle"],
  [CLIENT, "the npm package @d2delta/client"]]
  .filter(([p]) => !existsSync(p)).map(([, what]) => what);
if (missing.length && process.env.CI === "true") {
  throw new Error(`missing: ${missing.join(", ")} (CI=true: failing instead of skipping)`);
}
const skip = missing.length ? `missing: ${missing.join(", ")}` : false;

/** d2deltad's CPU seconds so far (utime + stime). */
function cpuSeconds(pid) {
  const stat = readFileSync(`/proc/${pid}/stat`, "utf8");
  const fields = stat.slice(stat.lastIndexOf(")") + 2).split(" ");
  return (Number(fields[11]) + Number(fields[12])) / 100;  // clock ticks: USER_HZ is 100 on Linux
}

async function cpuOver(pid, ms) {
  const c0 = cpuSeconds(pid), t0 = Date.now();
  await sleep(ms);
  return (cpuSeconds(pid) - c0) / ((Date.now() - t0) / 1000);  // cores
}

const pct = (sorted, p) => sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))] : NaN;
const ms = (t) => Number(t.seconds) * 1000 + t.nanos / 1e6;

/** `n` gRPC state streams at `intervalS` calling onState(state); returns their stop function. */
async function grpcStreams(target, n, intervalS, onState) {
  const d2 = await import(pathToFileURL(CLIENT).href);
  const robot = new d2.Robot(d2.createTransport({ protocol: "grpc", target }));
  const abort = new AbortController();
  const done = [];
  for (let i = 0; i < n; i++) {
    done.push((async () => {
      for await (const s of robot.watchState({ intervalS, signal: abort.signal })) onState(s);
    })());
  }
  return async () => {
    abort.abort();
    await Promise.all(done);
  };
}

describe("stream cost: browser (Connect) against gRPC", { skip }, () => {
  let server, browser;

  before(async () => {
    server = await startServer({ binary: D2DELTAD, webRoot: WEB });
    const { chromium } = await import("playwright-core");
    browser = await chromium.launch({ executablePath: CHROMIUM, args: ["--no-sandbox", "--headless=new"] });
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  test(`${STREAMS} streams of each kind at 50 Hz`, async () => {
    const pid = server.proc.pid;
    const idle = await cpuOver(pid, WINDOW_MS);

    // gRPC: the same request as the HMI's (20 ms).
    const grpcLatencies = [];
    const stopGrpc = await grpcStreams(server.grpc, STREAMS, 0.02,
      (state) => grpcLatencies.push(Date.now() - ms(state.time)));
    await sleep(1000);
    grpcLatencies.length = 0;
    const withGrpc = await cpuOver(pid, WINDOW_MS);
    const grpcCount = grpcLatencies.length;
    await stopGrpc();
    await sleep(500);

    // Browsers: one HMI page each (one StreamState each, nothing else once loaded).
    const context = await browser.newContext({ viewport: { width: 1000, height: 700 } });
    const pages = [];
    for (let i = 0; i < STREAMS; i++) {
      const p = await context.newPage();
      await p.goto(`${server.url}/`);
      pages.push(p);
    }
    for (const p of pages) {
      await p.waitForFunction(() => window.__d2hmi?.statesDrawn > 0, null, { timeout: 20000 });
    }
    await sleep(1000);
    for (const p of pages) {
      await p.evaluate(() => { window.__d2hmi.latenciesMs.length = 0; window.__d2hmi.arrivalLatenciesMs.length = 0; });
    }
    const withBrowsers = await cpuOver(pid, WINDOW_MS);
    const browserLatencies = [], arrivals = [];
    for (const p of pages) {
      browserLatencies.push(...await p.evaluate(() => window.__d2hmi.latenciesMs));
      arrivals.push(...await p.evaluate(() => window.__d2hmi.arrivalLatenciesMs));
    }
    await context.close();

    const g = grpcLatencies.slice().sort((a, b) => a - b);
    const b = browserLatencies.slice().sort((a, b2) => a - b2);
    const a = arrivals.slice().sort((x, y) => x - y);
    const perGrpc = (withGrpc - idle) / STREAMS, perBrowser = (withBrowsers - idle) / STREAMS;
    console.log(`server CPU: idle ${(idle * 100).toFixed(1)} % of a core; per stream: gRPC ` +
      `${(perGrpc * 100).toFixed(2)} %, browser (Connect over HTTP/1.1) ${(perBrowser * 100).toFixed(2)} %; ` +
      `ratio ${(perBrowser / perGrpc).toFixed(2)} (not gated)`);
    const ratio = (x, y) => (x / Math.max(0.5, y)).toFixed(2);
    console.log(`latency from the state's time to its arrival: gRPC (Node) p50 ${pct(g, 0.5).toFixed(1)} ms, ` +
      `p99 ${pct(g, 0.99).toFixed(1)} ms; browser (Connect) p50 ${pct(a, 0.5)} ms, p99 ${pct(a, 0.99)} ms; ` +
      `ratios p50 ${ratio(pct(a, 0.5), pct(g, 0.5))}, p99 ${ratio(pct(a, 0.99), pct(g, 0.99))} ` +
      `(gRPC below 0.5 ms taken as 0.5; the browser's clock has 1 ms steps; not gated)`);
    console.log(`state to screen in the browser (to the animation frame that drew it): p50 ${pct(b, 0.5)} ms, ` +
      `p99 ${pct(b, 0.99)} ms (not gated)`);
    assert.ok(grpcCount > 0, "the gRPC streams delivered states");
    assert.ok(browserLatencies.length > 0, "the browser streams drew states");
  });
});
