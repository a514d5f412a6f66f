#!/usr/bin/env node
// Makes docs/hmi.md's screenshots (docs/img/hmi-*.png) from a real run: a
// d2deltad of the build (sim backend), Chromium, the paper's circle (two
// turns of radius 20 mm about (0, -155) at 100 mm/s) run from the HMI.
//
//   node scripts/hmi-screenshots.mjs [OUT_DIR]     (D2DELTA_BUILD_DIR: the build)
import { chromium } from "playwright-core";
import { join, resolve, dirname } from "node:path";
import { fileURLToPath } from "node:url";
import { mkdirSync } from "node:fs";
import { startServer, robotState, until, f, speed } from "../tests/web/server.mjs";

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..");
const BUILD = resolve(process.env.D2DELTA_BUILD_DIR ?? join(ROOT, "build"));
const out = resolve(process.argv[2] ?? join(ROOT, "docs", "img"));
mkdirSync(out, { recursive: true });

const server = await startServer({ binary: process.env.D2DELTA_D2DELTAD ?? join(BUILD, "bin", "d2deltad"),
  webRoot: join(BUILD, "web") });
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", args: ["--no-sandbox", "--headless=new"] });
try {
  const page = await browser.newPage({ viewport: { width: 1180, height: 760 } });
  await page.goto(`${server.url}/`);
  await page.waitForSelector("#role[data-role]");
  await page.click("#btn-acquire");
  await page.waitForSelector("#btn-release:not([disabled])");
  await page.click("#btn-enable");
  await until("enabled", async () => f(await robotState(server.url), "controller_state", "") === "CONTROLLER_STATE_IDLE");
  let motions = 0;
  const run = async () => {
    await page.click("#btn-preview");
    await page.waitForSelector("#plan-summary");
    await page.waitForSelector("#btn-execute:not([disabled])");
    await page.click("#btn-execute");
    motions++;
    await until("the motion started", async () => Number(f(await robotState(server.url), "last_motion_id", "0")) >= motions);
  };
  const rest = () => until("rest", async () => {
    const s = await robotState(server.url);
    return Number(f(s, "active_motion_id", "0")) === 0 && speed(s) < 0.01;
  });
  // To the circle's start, then the circle: preview first (the plan drawn), then run it.
  await page.selectOption("#move-kind", "linear");
  await page.fill("#move-x", "20");
  await page.fill("#move-y", "-155");
  await run();
  await rest();
  await page.selectOption("#move-kind", "circle");
  await page.fill("#move-cx", "0");
  await page.fill("#move-cy", "-155");
  await page.fill("#move-turns", "2");
  await page.fill("#move-speed", "100");
  await run();
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.waitForTimeout(1200);  // the trail: most of a turn
  await page.screenshot({ path: join(out, "hmi-live.png"), clip: { x: 0, y: 0, width: 1180, height: 680 } });
  await rest();
  await page.click("#tab-records");
  await page.waitForSelector("#motions-body tr[data-motion] button");
  await page.click("#motions-body tr[data-motion] button");
  await page.waitForSelector("#record-detail .chart");
  await page.waitForTimeout(300);
  const box = await page.locator("#page-records").boundingBox();
  await page.setViewportSize({ width: 1180, height: Math.ceil(box.y + box.height) + 10 });
  await page.screenshot({ path: join(out, "hmi-records.png"), clip: { x: box.x, y: box.y, width: box.width, height: Math.min(box.height, 760) } });
} finally {
  await browser.close();
  await server.stop();
}
