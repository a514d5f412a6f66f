// An onLost callback that throws (the application's bug) against a real
// d2deltad: the process goes on, the exception is reported on
// console.error, calls still reject with the LeaseLostError and release()
// still resolves, whether the heartbeat or a call found the lease lost.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { D2DELTAD, WEB, importPackage, skipUnlessBuilt, startServer, until } from "./package.mjs";

const skip = skipUnlessBuilt();

/** Runs `body` with console.error and unhandled rejections recorded instead of printed or fatal. */
async function recording(body) {
  const printed = [], unhandled = [];
  const onUnhandled = (e) => unhandled.push(e);
  const consoleError = console.error;
  console.error = (...args) => printed.push(args);
  process.on("unhandledRejection", onUnhandled);
  try {
    await body();
    // An unhandled rejection is reported after the microtasks run out.
    await new Promise((r) => setImmediate(r));
  } finally {
    process.off("unhandledRejection", onUnhandled);
    console.error = consoleError;
  }
  return { printed, unhandled };
}

const throwingOnLost = () => { throw new Error("the application's onLost bug"); };

describe("an onLost that throws", { skip }, () => {
  let server, d2, transport;

  before(async () => {
    d2 = await importPackage();
    server = await startServer({ binary: D2DELTAD, webRoot: WEB });
    transport = d2.createTransport({ baseUrl: server.url });
  });

  after(async () => {
    await server?.stop();
  });

  test("in the heartbeat: reported; the next call rejects with LeaseLostError; release() resolves", async () => {
    const robot = new d2.Robot(transport);
    const admin = new d2.Robot(transport);
    let taken;
    const { printed, unhandled } = await recording(async () => {
      try {
        const lease = await robot.lease("ts-throwing-heartbeat", { ttlS: 0.5, onLost: throwingOnLost });
        taken = await admin.lease("ts-admin", { takeOver: true });
        await until("the heartbeat to find the lease taken", () => lease.lost !== null);
        await assert.rejects(robot.enable(), (e) => e === lease.lost && e instanceof d2.LeaseLostError);
        await lease.release();
      } finally {
        await taken?.release();
      }
    });
    assert.deepEqual(unhandled, []);
    assert.equal(printed.length, 1);
    assert.match(String(printed[0][1]?.message), /the application's onLost bug/);
  });

  test("in a call that finds the lease taken: the call rejects with LeaseLostError, not the callback's error", async () => {
    const robot = new d2.Robot(transport);
    const admin = new d2.Robot(transport);
    let taken;
    const { printed, unhandled } = await recording(async () => {
      try {
        // A 60 s lease renews every 20 s: the call, not the heartbeat, finds it taken.
        const lease = await robot.lease("ts-throwing-call", { ttlS: 60, onLost: throwingOnLost });
        taken = await admin.lease("ts-admin", { takeOver: true });
        await assert.rejects(robot.enable(), (e) => {
          assert.ok(e instanceof d2.LeaseLostError, String(e));
          assert.equal(e.reason, d2.ErrorReason.LEASE_TAKEN);
          return true;
        });
        await assert.rejects(robot.enable(), (e) => e === lease.lost);
        await lease.release();
      } finally {
        await taken?.release();
      }
    });
    assert.deepEqual(unhandled, []);
    assert.equal(printed.length, 1);
  });

  test("an async onLost that rejects is reported too", async () => {
    const robot = new d2.Robot(transport);
    const admin = new d2.Robot(transport);
    let taken;
    const { printed, unhandled } = await recording(async () => {
      try {
        const lease = await robot.lease("ts-rejecting", { ttlS: 60, onLost: async () => throwingOnLost() });
        taken = await admin.lease("ts-admin", { takeOver: true });
        await assert.rejects(robot.enable(), d2.LeaseLostError);
        await lease.release();
      } finally {
        await taken?.release();
      }
    });
    assert.deepEqual(unhandled, []);
    assert.equal(printed.length, 1);
  });
});
