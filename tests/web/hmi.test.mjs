// The web HMI in a real browser (issue 18): Debian's Chromium driven by
// playwright-core against a d2deltad of this build (sim backend) serving
// the bundle of this build. Gates on what happened, never on how fast: the
// timeouts are hang guards. Measures and prints the first live frame's time
// and the state-to-screen latency (p50, p99) without gating them.
// Screenshots go to BUILD/test-artifacts/hmi/.
//
//   node --test tests/web/        (D2DELTA_BUILD_DIR: the build, default build/)
// CI=true: a missing Chromium, server or bundle fails instead of skipping.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { existsSync, mkdirSync, mkdtempSync, readdirSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { gzipSync } from "node:zlib";
import {
  authConfig, call, f, robotState, sleep, speed, startServer, tool, until,
} from "./server.mjs";

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
const BUILD = resolve(process.env.D2DELTA_BUILD_DIR ?? join(ROOT, "build"));
const D2DELTAD = process.env.D2DELTA_D2DELTAD ?? join(BUILD, "bin", "d2deltad");
const WEB = join(BUILD, "web");
const CHROMIUM = process.env.D2DELTA_CHROMIUM ?? "/usr/bin/chromium";
const ARTIFACTS = join(BUILD, "test-artifacts", "hmi");
const BUNDLE_LIMIT_GZIP = 300 * 1024;

const missing = [[CHROMIUM, "chromium (apt-get install chromium)"], [D2DELTAD, "d2deltad (the build)"],
  [join(WEB, "index.html"), "the HMI bundle (the build's d2delta_web target)"]]
  .filter(([p]) => !existsSync(p)).map(([, what]) => what);
if (missing.length && process.env.CI === "true") {
  throw new Error(`missing: ${missing.join(", ")} (CI=true: failing instead of skipping)`);
}
const skip = missing.length ? `missing: ${missing.join(", ")}` : false;

let playwright;
if (!skip) playwright = await import("playwright-core");

function percentile(sorted, p) {
  return sorted.length ? sorted[Math.min(sorted.length - 1, Math.floor(p * sorted.length))] : NaN;
}

async function launch() {
  return playwright.chromium.launch({
    executablePath: CHROMIUM,
    // Root in CI: Chromium's sandbox needs an unprivileged user.
    args: ["--no-sandbox", "--headless=new"],
  });
}

async function openHmi(context, url) {
  const page = await context.newPage();
  page.on("pageerror", (e) => console.log(`page error: ${e.message}`));
  await page.goto(url);
  return page;
}

async function waitLive(page) {
  await page.waitForFunction(() => {
    const m = window.__d2hmi;
    return m && m.firstFrameMs !== null &&
      document.getElementById("connection")?.dataset.connection === "live" &&
      document.getElementById("role")?.dataset.role !== undefined;
  }, null, { timeout: 20000 });
}

async function shot(page, name) {
  mkdirSync(ARTIFACTS, { recursive: true });
  await page.screenshot({ path: join(ARTIFACTS, `${name}.png`), fullPage: true });
}

async function atRest(url) {
  return until("the robot at rest", async () => {
    const s = await robotState(url);
    return Number(f(s, "active_jog_id", "0")) === 0 && Number(f(s, "active_motion_id", "0")) === 0 &&
      speed(s) < 0.01 && s;
  });
}

/** Holds a button down for ms, returns the state seen just before the release. */
async function hold(page, url, selector, ms) {
  await page.locator(selector).hover();
  await page.mouse.down();
  await sleep(ms);
  const during = await robotState(url);
  await page.mouse.up();
  return during;
}

describe("web HMI (Chromium)", { skip }, () => {
  let server, browser, context, page;
  const latencies = [];

  before(async () => {
    // A 1 s deadman instead of 200 ms: the page sends every 50 ms either
    // way, and a loaded CI machine (the sanitizer build compiles beside this
    // step) must not end a held jog by a late timer. The deadman test
    // below still sees the deadman end the jog.
    const dir = mkdtempSync(join(tmpdir(), "d2delta-web-config-"));
    const config = join(dir, "d2deltad.yaml");
    writeFileSync(config, "motion:\n  jog:\n    timeout: 1s\n");
    server = await startServer({ binary: D2DELTAD, webRoot: WEB, args: ["--config", config] });
    browser = await launch();
    context = await browser.newContext({ viewport: { width: 1400, height: 1000 } });
  });

  after(async () => {
    if (page && !page.isClosed()) {
      latencies.push(...await page.evaluate(() => window.__d2hmi.latenciesMs));
    }
    const sorted = latencies.slice().sort((a, b) => a - b);
    console.log(`state-to-screen latency (state time to the frame that drew it, Date.now()): ` +
      `p50 ${percentile(sorted, 0.5)} ms, p99 ${percentile(sorted, 0.99)} ms over ${sorted.length} states (not gated)`);
    await browser?.close();
    await server?.stop();
  });

  test("the bundle is small, local and CSP-clean", () => {
    // Everything the build wrote: the page, its script and its chunks, the stylesheet.
    const files = readdirSync(WEB).filter((n) => /\.(html|js|css)$/.test(n)).sort();
    assert.ok(files.includes("app.js") && files.includes("app.css") && files.includes("index.html"));
    let gz = 0;
    for (const name of files) gz += gzipSync(readFileSync(join(WEB, name)), { level: 9 }).length;
    console.log(`bundle: ${files.join(" + ")} = ${(gz / 1024).toFixed(1)} kB gzipped (limit 300 kB)`);
    assert.ok(gz <= BUNDLE_LIMIT_GZIP, `bundle ${gz} B gzipped > ${BUNDLE_LIMIT_GZIP} B`);
    const html = readFileSync(join(WEB, "index.html"), "utf8");
    assert.doesNotMatch(html, /<script(?![^>]*\bsrc=)[^>]*>/, "an inline script");
    assert.doesNotMatch(html, /\sstyle=/, "an inline style attribute");
    assert.doesNotMatch(html, /(src|href)="(https?:)?\/\//, "an absolute URL (CDN)");
  });

  test("the page loads and shows live state", async () => {
    page = await openHmi(context, `${server.url}/`);
    await waitLive(page);
    const first = await page.evaluate(() => window.__d2hmi.firstFrameMs);
    console.log(`first live frame: ${first.toFixed(0)} ms after navigation (not gated)`);
    // Several states drawn, and the words agree with the server.
    await page.waitForFunction(() => window.__d2hmi.statesDrawn >= 5, null, { timeout: 20000 });
    const s = await robotState(server.url);
    const name = f(s, "controller_state", "").replace("CONTROLLER_STATE_", "");
    await page.waitForFunction((n) => document.getElementById("status-panel").dataset.state === n, name);
    assert.equal(await page.textContent("#role"), "admin");  // authentication off: everyone is admin
    const rate = await page.evaluate(async () => {
      const m = window.__d2hmi, f0 = m.framesDrawn, s0 = m.statesDrawn, t0 = performance.now();
      await new Promise((r) => setTimeout(r, 1000));
      const dt = (performance.now() - t0) / 1000;
      return { fps: (m.framesDrawn - f0) / dt, sps: (m.statesDrawn - s0) / dt };
    });
    console.log(`live view: ${rate.fps.toFixed(0)} frames/s drawing ${rate.sps.toFixed(0)} new states/s (not gated)`);
    await shot(page, "live");
  });

  test("lease, Enable, a +x jog held 1 s moves the tool +x, releasing brings it to rest", async () => {
    await page.click("#btn-acquire");
    await page.waitForSelector("#btn-release:not([disabled])");
    await page.click("#btn-enable");
    await until("IDLE", async () => f(await robotState(server.url), "controller_state", "") === "CONTROLLER_STATE_IDLE");
    const start = tool(await atRest(server.url));
    const during = await hold(page, server.url, "#jog-right", 1000);
    assert.ok(speed(during) > 1, `moving while held (${speed(during)} mm/s)`);
    const rest = tool(await atRest(server.url));
    assert.ok(rest.x - start.x > 2, `x rose: ${start.x} -> ${rest.x}`);
    assert.ok(Math.abs(rest.y - start.y) < 0.5, `y kept: ${start.y} -> ${rest.y}`);
    // The page's EndJog answer may land after the robot is seen at rest
    // (two connections): wait for it (failed once in CI when read at once).
    await page.waitForFunction(() => window.__d2hmi.jogEndReason !== "", null, { timeout: 10000 });
    const reason = await page.evaluate(() => window.__d2hmi.jogEndReason);
    assert.doesNotMatch(reason, /deadman/, "released, not timed out");

    // The keyboard too: ArrowUp is +y.
    await page.keyboard.down("ArrowUp");
    await sleep(600);
    await page.keyboard.up("ArrowUp");
    const up = tool(await atRest(server.url));
    assert.ok(up.y - rest.y > 1, `y rose by the keyboard: ${rest.y} -> ${up.y}`);
  });

  test("joint jog, the speed override", async () => {
    await page.selectOption("#jog-mode", { label: "Joint (θ1, θ4)" });
    const before = f(f(await atRest(server.url), "measured_joints", {}), "theta1_rad");
    await hold(page, server.url, "#jog-right", 500);  // θ1 +
    const after = f(f(await atRest(server.url), "measured_joints", {}), "theta1_rad");
    assert.ok(after - before > 0.01, `theta1 rose: ${before} -> ${after}`);
    await page.selectOption("#jog-mode", { label: "Cartesian (x, y mm)" });

    await page.locator("#override").fill("50");
    await until("override 50 %", async () => f(await robotState(server.url), "speed_override_percent") === 50);
    await page.locator("#override").fill("100");
    await until("override 100 %", async () => f(await robotState(server.url), "speed_override_percent") === 100);
  });

  test("a jog held at the workspace edge shows the way out, and that button leads back", async () => {
    // Issue 20's case: straight down until the jog holds at an edge.
    await page.locator("#jog-speed").fill("100");
    await page.locator("#jog-down").hover();
    await page.mouse.down();
    await page.waitForFunction(() => document.getElementById("jog-way-out").dataset.limit !== "",
      null, { timeout: 20000 });
    // Truth: the server's state names the edge the jog is held at.
    const heldAt = await until("the state names the edge", async () =>
      f(await robotState(server.url), "jog_limit", "") || false);
    const shown = await page.evaluate(() => {
      const e = document.getElementById("jog-way-out");
      return { limit: e.dataset.limit, text: e.textContent };
    });
    await page.mouse.up();
    assert.equal(shown.limit, heldAt);
    assert.match(shown.text, new RegExp(`^Held at the ${heldAt}: the way out is \\+y`), shown.text);
    const edge = tool(await atRest(server.url));
    await page.waitForFunction(() => document.getElementById("jog-way-out").textContent.startsWith("Last held"),
      null, { timeout: 10000 });
    await shot(page, "jog-way-out");
    // The button it names moves the robot back inside, unheld.
    const first = shown.text.match(/the way out is (\S+)/)[1];
    const button = { "-x": "#jog-left", "+x": "#jog-right", "+y": "#jog-up", "-y": "#jog-down" }[first];
    const during = await hold(page, server.url, button, 1500);
    assert.equal(f(during, "jog_limit", ""), "", "not held on the way back");
    const back = tool(await atRest(server.url));
    assert.ok(back.y - edge.y > 5, `back inside: y ${edge.y} -> ${back.y}`);
    await page.locator("#jog-speed").fill("50");
  });

  test("taught points: teach, rename, line to (previewed), delete", async () => {
    await page.fill("#teach-name", "pick");
    await page.click("#btn-teach");
    await page.waitForSelector('#points-body tr[data-point="pick"]');
    const listed = f(await call(server.url, "CellService", "ListTaughtPoints", {}), "points", []);
    assert.deepEqual(listed.map((p) => f(p, "point_id", "")), ["pick"]);
    await page.fill('#points-body tr[data-point="pick"] input.rename', "pick-a");
    await page.click('#points-body tr[data-point="pick"] button:has-text("Rename")');
    await page.waitForSelector('#points-body tr[data-point="pick-a"]');
    await page.click('#points-body tr[data-point="pick-a"] button:has-text("Line to")');
    await page.waitForSelector("#plan-summary");
    assert.match(await page.textContent("#plan-summary"), /line to pick-a/);
    await page.click('#points-body tr[data-point="pick-a"] button:has-text("Delete")');
    await page.waitForSelector('#points-body tr[data-point="pick-a"]', { state: "detached" });
    // A name the server refuses: its message and reason are shown.
    await page.fill("#teach-name", "Bad Name");
    await page.click("#btn-teach");
    await page.waitForFunction(() => document.getElementById("last-error").dataset.reason === "INVALID_VALUE");
    assert.match(await page.textContent("#last-error-text"), /CreateTaughtPoint: INVALID_ARGUMENT: .*reason INVALID_VALUE/);
  });

  test("a plan preview shows the server's plan, and the move runs to its end", async () => {
    await page.selectOption("#move-kind", "linear");
    await page.fill("#move-x", "20");
    await page.fill("#move-y", "-160");
    await page.click("#btn-preview");
    const shown = Number(await page.getAttribute("#plan-summary", "data-duration-s", { timeout: 20000 }));
    const plan = await call(server.url, "MotionService", "PlanMotion",
      { linear: { target: { x_mm: 20, y_mm: -160 } } });
    const d = f(plan, "duration", "0s");
    const planned = Number(String(d).replace(/s$/, ""));
    console.log(`plan preview ${shown} s, PlanMotion ${planned} s`);
    assert.ok(Math.abs(shown - planned) < 1e-6, `preview ${shown} s vs PlanMotion ${planned} s`);
    await shot(page, "moves");
    await page.click("#btn-execute");
    await page.waitForFunction(() => document.getElementById("move-progress").dataset.outcome === "SUCCEEDED",
      null, { timeout: 30000 });
    const at = tool(await atRest(server.url));
    assert.ok(Math.hypot(at.x - 20, at.y + 160) < 0.1, `arrived: ${at.x}, ${at.y}`);
  });

  // Fills the move form, previews, executes; the running motion's id.
  async function executeLineFromForm(p, x, y, speed) {
    await p.fill("#move-x", x);
    await p.fill("#move-y", y);
    await p.fill("#move-speed", speed);
    await p.click("#btn-preview");
    await p.waitForSelector("#plan-summary");
    await p.click("#btn-execute");
    const s = await until("a motion running", async () => {
      const st = await robotState(server.url);
      return Number(f(st, "active_motion_id", "0")) !== 0 && st;
    });
    return f(s, "active_motion_id");
  }

  test("Stop ends a running move", async () => {
    const id = await executeLineFromForm(page, "-40", "-150", "15");
    await page.click("#btn-stop");
    const m = await until("the motion's end", async () => {
      const r = f(await call(server.url, "MotionService", "GetMotion", { motion_id: id }), "motion", {});
      return f(f(r, "progress", {}), "phase", "") === "MOTION_PHASE_ENDED" && r;
    });
    assert.equal(f(m, "outcome"), "MOTION_OUTCOME_STOPPED");
    await atRest(server.url);
  });

  test("records: the stopped motion's plots and its CSV", async () => {
    await page.click("#tab-records");
    await page.waitForSelector("#motions-body tr[data-motion] button");
    await page.click("#motions-body tr[data-motion] button");
    await page.waitForSelector("#record-summary");
    assert.ok(Number(await page.getAttribute("#record-summary", "data-samples")) > 10);
    // X and Y of position, velocity, acceleration; the error (uPlot's chunk loads with the first).
    await page.waitForFunction(() => document.querySelectorAll("#record-detail .chart canvas").length === 7,
      null, { timeout: 20000 });
    // Downloaded as the operator would (the page's CSP allows no fetch of its blob: URL).
    const [download] = await Promise.all([page.waitForEvent("download"), page.click("#csv-link")]);
    assert.match(download.suggestedFilename(), /^motion-\d+\.csv$/);
    const csv = readFileSync(await download.path(), "utf8");
    const lines = csv.trim().split("\r\n");
    assert.match(lines[0], /^time_s,braking,planned_x_mm,/);
    assert.ok(lines.length > 10);
    await shot(page, "records");
  });

  test("calibration: a job from a samples file, its report", async () => {
    // Samples: FK of a joint grid by the server itself (a perfect robot).
    const t1 = [], t4 = [];
    for (let i = 0; i < 5; i++) for (let j = 0; j < 5; j++) {
      t1.push(-1.4 + i * 0.5); t4.push(-0.6 + j * 0.5);
    }
    const fk = await call(server.url, "KinematicsService", "BatchForwardKinematics",
      { theta1_rad: t1, theta4_rad: t4 });
    const xs = f(fk, "x_mm", []), ys = f(fk, "y_mm", []);
    const rows = ["theta1_rad,theta4_rad,x_mm,y_mm"];
    xs.forEach((x, i) => rows.push(`${t1[i]},${t4[i]},${x},${ys[i]}`));
    const dir = mkdtempSync(join(tmpdir(), "d2delta-web-cal-"));
    const file = join(dir, "samples.csv");
    writeFileSync(file, rows.join("\n") + "\n");
    await page.click("#tab-calibration");
    await page.setInputFiles("#samples-file", file);
    await page.fill("#job-label", "browser test");
    await page.click("#btn-create-job");
    await page.waitForSelector("#calibration-report [data-verdict]", { timeout: 60000 });
    const verdict = await page.getAttribute("#calibration-report [data-verdict]", "data-verdict");
    assert.ok(verdict !== "UNSPECIFIED", `verdict ${verdict}`);
    await shot(page, "calibration");
    await page.click("#tab-moves");
  });

  test("closing the page mid-jog: the deadman brings the robot to rest", async () => {
    await page.click("#btn-release");
    await page.waitForSelector("#btn-acquire:not([disabled])");
    const tab = await openHmi(context, `${server.url}/`);
    await waitLive(tab);
    await tab.click("#btn-acquire");
    await tab.waitForSelector("#btn-release:not([disabled])");
    await tab.locator("#jog-left").hover();
    await tab.mouse.down();
    await until("jogging", async () => speed(await robotState(server.url)) > 1);
    // The robot moves as soon as the server runs StartJog; its answer (the
    // jog id) reaches the page a moment later.
    await tab.waitForFunction(() => window.__d2hmi.jogId !== "");
    const { jogId, leaseId } = await tab.evaluate(() => window.__d2hmi);
    latencies.push(...await tab.evaluate(() => window.__d2hmi.latenciesMs));
    await tab.close();  // the button still held
    await atRest(server.url);
    // The session's summary, asked for after the fact: how it ended.
    const end = await call(server.url, "MotionService", "EndJog", { lease_id: leaseId, jog_id: jogId });
    console.log(`closed tab's jog: ${f(end, "end_reason", "")}`);
    assert.match(f(end, "end_reason", ""), /deadman/);
  });

  test("the network drops mid-jog: the updates stop, the deadman brakes, the lease lapses", async () => {
    await page.bringToFront();
    await page.click("#btn-acquire");
    await page.waitForSelector("#btn-release:not([disabled])");
    await page.locator("#jog-down").hover();
    await page.mouse.down();
    await until("jogging", async () => speed(await robotState(server.url)) > 1);
    await context.setOffline(true);
    await atRest(server.url);
    await page.waitForFunction(() => /UpdateJog \(jog \d+ ended; press again\)/.test(document.getElementById("messages").textContent));
    // No renewal gets through either: after its time to live the page lets the lease go.
    await page.waitForFunction(() => /RenewLease \(no answer/.test(document.getElementById("messages").textContent));
    await page.mouse.up();
    await context.setOffline(false);
    await page.waitForSelector("#btn-acquire:not([disabled])", { timeout: 20000 });
  });

  test("two open tabs, and Stop from the other one still goes through", async () => {
    await page.bringToFront();
    await page.click("#btn-acquire");
    await page.waitForSelector("#btn-release:not([disabled])");
    const other = await openHmi(context, `${server.url}/`);
    await waitLive(other);
    await page.bringToFront();
    const id = await executeLineFromForm(page, "30", "-170", "15");
    await other.bringToFront();
    await other.click("#btn-stop");
    const m = await until("the motion's end", async () => {
      const r = f(await call(server.url, "MotionService", "GetMotion", { motion_id: id }), "motion", {});
      return f(f(r, "progress", {}), "phase", "") === "MOTION_PHASE_ENDED" && r;
    });
    assert.equal(f(m, "outcome"), "MOTION_OUTCOME_STOPPED");
    await other.close();
  });

  test("the server restarts: the page shows it, reconnects its stream and carries on", async () => {
    const port = new URL(server.url).port;
    await server.stop();
    await page.waitForFunction(() => document.getElementById("connection").dataset.connection === "reconnecting",
      null, { timeout: 20000 });
    server = await startServer({ binary: D2DELTAD, webRoot: WEB, httpListen: `127.0.0.1:${port}` });
    await page.waitForFunction(() => document.getElementById("connection").dataset.connection === "live",
      null, { timeout: 30000 });
    // The new server's state: a fresh controller, DISABLED, nobody's lease.
    await page.waitForFunction(() => document.getElementById("status-panel").dataset.state === "DISABLED");
    await page.waitForSelector("#btn-acquire:not([disabled])", { timeout: 20000 });
  });
});

describe("web HMI with tokens (Chromium)", { skip }, () => {
  let server, browser;
  const tokens = [["watcher", "observer", "tok-observer-0123456789"],
    ["cell-plc", "operator", "tok-operator-0123456789"]];

  before(async () => {
    const dir = mkdtempSync(join(tmpdir(), "d2delta-web-auth-"));
    server = await startServer({ binary: D2DELTAD, webRoot: WEB, args: ["--config", authConfig(dir, tokens)] });
    browser = await launch();
  });

  after(async () => {
    await browser?.close();
    await server?.stop();
  });

  test("a bad token stays at the login; an observer sees the motion controls disabled, Stop enabled", async () => {
    const context = await browser.newContext({ viewport: { width: 1400, height: 1000 } });
    const page = await openHmi(context, `${server.url}/`);
    await page.waitForSelector("#login:not([hidden])");
    await page.fill("#token", "not-a-token");
    await page.click("#login-button");
    await page.waitForFunction(() => /UNAUTHENTICATED/.test(document.getElementById("login-error").textContent));
    await shot(page, "login");
    await page.fill("#token", "tok-observer-0123456789");
    await page.click("#login-button");
    await waitLive(page);
    assert.equal(await page.textContent("#role"), "observer");
    for (const id of ["btn-acquire", "btn-enable", "btn-reset", "jog-right", "btn-teach", "override"]) {
      assert.ok(await page.isDisabled(`#${id}`), `#${id} disabled for an observer`);
      assert.match(await page.getAttribute(`#${id}`, "data-reason"), /operator role/, `#${id}'s reason`);
    }
    for (const id of ["btn-stop", "btn-stop-off", "btn-stop-now", "btn-preview"]) {
      assert.ok(await page.isEnabled(`#${id}`), `#${id} enabled for an observer`);
    }
    await shot(page, "observer");
    // The operator may take the lease.
    await page.click("#logout");
    await page.waitForSelector("#login:not([hidden])");
    await page.fill("#token", "tok-operator-0123456789");
    await page.click("#login-button");
    await waitLive(page);
    assert.equal(await page.textContent("#role"), "operator");
    assert.ok(await page.isEnabled("#btn-acquire"));
    await context.close();
  });
});
