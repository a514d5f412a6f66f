// The Robot helpers of @d2delta/client against a real d2deltad (sim
// backend), over both transports: Connect (HTTP/1.1, JSON) and gRPC
// (HTTP/2, h2c on loopback). Truth: paper-notes' values, round trips, the
// documented contract (docs/api.md: reasons and their metadata; motions end
// at their target; a jog moves along its axis and rests after EndJog).
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { D2DELTAD, WEB, importPackage, skipUnlessBuilt, startServer, until } from "./package.mjs";

const skip = skipUnlessBuilt();

const speedOf = (s) => Math.hypot(s.toolVelocity?.vxMmPerS ?? 0, s.toolVelocity?.vyMmPerS ?? 0);

for (const protocol of ["connect", "grpc"]) {
  describe(`Robot over ${protocol}`, { skip }, () => {
    let server, d2, robot;
    const atRest = (s) => s.controllerState === d2.ControllerState.IDLE && s.activeJogId === 0n && speedOf(s) < 0.05;

    before(async () => {
      d2 = await importPackage();
      server = await startServer({ binary: D2DELTAD, webRoot: WEB });
      robot = new d2.Robot(d2.createTransport(protocol === "grpc"
        ? { protocol, target: server.grpc } : { protocol, baseUrl: server.url }));
    });

    after(async () => {
      await server?.stop();
    });

    test("FK of paper-notes' joint angles", async () => {
      // paper-notes: FK(0.2, -0.1) = (-4.801082059, -124.382498598) mm.
      const fk = await robot.fk(0.2, -0.1);
      assert.ok(Math.abs(fk.configuration.tool.xMm + 4.801082059) < 5e-10, `x ${fk.configuration.tool.xMm}`);
      assert.ok(Math.abs(fk.configuration.tool.yMm + 124.382498598) < 5e-10, `y ${fk.configuration.tool.yMm}`);
      assert.equal(fk.withinLimits, true);
    });

    test("IK and FK round trip, one point and a batch", async () => {
      const q = (await robot.ik(10, -150)).solutions[0].joints;
      // paper-notes: IK(10, -150), elbows out = (-0.367604772570, 0.202245426175).
      assert.ok(Math.abs(q.theta1Rad + 0.367604772570) < 1e-9);
      const back = (await robot.fk(q.theta1Rad, q.theta4Rad)).configuration.tool;
      assert.ok(Math.hypot(back.xMm - 10, back.yMm + 150) < 1e-9, `FK(IK) = (${back.xMm}, ${back.yMm})`);
      const xs = [0, 20, -30, 15], ys = [-150, -140, -170, -160];
      const ik = await robot.batchIk(xs, ys);
      assert.deepEqual(ik.statuses, xs.map(() => d2.PointStatus.OK));
      const fk = await robot.batchFk(ik.theta1Rad, ik.theta4Rad);
      xs.forEach((x, i) => assert.ok(Math.hypot(fk.xMm[i] - x, fk.yMm[i] - ys[i]) < 1e-9, `point ${i}`));
    });

    test("a move waits for its end and ends at its target; wait: false returns at the start", async () => {
      const lease = await robot.lease(`ts-${protocol}`);
      try {
        await robot.enable();
        const done = await robot.moveLine(20, -155);
        assert.equal(done.outcome, d2.MotionOutcome.SUCCEEDED);
        const s = await robot.state();
        assert.ok(Math.hypot(s.tool.xMm - 20, s.tool.yMm + 155) < 0.05, `tool (${s.tool.xMm}, ${s.tool.yMm})`);
        const started = await robot.moveLine(-20, -155, { wait: false });
        assert.notEqual(started.progress?.phase, d2.MotionPhase.ENDED);
        assert.ok([d2.MotionOutcome.QUEUED, d2.MotionOutcome.RUNNING].includes(started.outcome),
          `outcome ${d2.MotionOutcome[started.outcome]} at the start`);
        const ended = await robot.waitMotion(started.motionId);
        assert.equal(ended.outcome, d2.MotionOutcome.SUCCEEDED);
        const q = (await robot.ik(0, -160)).solutions[0].joints;
        await robot.moveJoints(q.theta1Rad, q.theta4Rad);
        const j = (await robot.state()).measuredJoints;
        assert.ok(Math.abs(j.theta1Rad - q.theta1Rad) < 1e-3 && Math.abs(j.theta4Rad - q.theta4Rad) < 1e-3);
        await robot.movePath([[10, -150], [10, -165]], { blendMm: 2 });
        await robot.moveArc([0, -165], { sweepRad: Math.PI / 2 });
        // A quarter turn about (0, -165) from (10, -165): (0, -155).
        const a = (await robot.state()).tool;
        assert.ok(Math.hypot(a.xMm, a.yMm + 155) < 0.05, `arc end (${a.xMm}, ${a.yMm})`);
      } finally {
        await lease.release();
      }
    });

    test("a stopped move rejects with MotionFailedError carrying its final status", async () => {
      const lease = await robot.lease(`ts-${protocol}`);
      try {
        await robot.enable();
        const move = robot.moveLine(40, -150, { limits: { toolSpeedMmPerS: 10 } });
        await until("the move to run", async () => (await robot.state()).activeMotionId !== 0n);
        await robot.stop();
        await assert.rejects(move, (e) => {
          assert.ok(e instanceof d2.MotionFailedError, e.message);
          assert.equal(e.status.outcome, d2.MotionOutcome.STOPPED);
          assert.match(e.message, /^ABORTED: motion \d+ STOPPED: /);
          return true;
        });
      } finally {
        await lease.release();
      }
    });

    test("refused calls reject with the class of their reason, naming field, value and limit", async () => {
      await assert.rejects(robot.moveLine(0, -150), (e) =>
        e instanceof d2.LeaseError && e.reason === d2.ErrorReason.LEASE_REQUIRED);
      await assert.rejects(robot.ik(0, -300), (e) =>
        e instanceof d2.BeyondReachError && e instanceof d2.OutOfRangeError && /x_mm = 0, y_mm = -300/.test(e.message));
      const lease = await robot.lease(`ts-${protocol}`);
      try {
        await robot.disable();
        await assert.rejects(robot.moveLine(10, -150), d2.NotEnabledError);
        await robot.enable();
        await assert.rejects(robot.moveLine(10, -150, { limits: { toolSpeedMmPerS: 1e6 } }), (e) => {
          assert.ok(e instanceof d2.OutOfRangeError, e.message);
          assert.equal(e.reason, d2.ErrorReason.LIMIT_EXCEEDED);
          assert.equal(e.field, "limits.tool_speed_mm_per_s");
          assert.equal(Number(e.value), 1e6);
          assert.ok(Number(e.limit) > 0 && Number(e.limit) < 1e6, `limit ${e.limit}`);
          assert.match(e.message, /tool_speed_mm_per_s/);
          return true;
        });
        const other = new d2.Robot(robot.transport);
        await assert.rejects(other.lease("someone else"), (e) =>
          e instanceof d2.LeaseError && e.reason === d2.ErrorReason.LEASE_HELD && e.metadata.holder === `ts-${protocol}`);
      } finally {
        await lease.release();
      }
    });

    test("the state stream yields states in order and ends on abort", async () => {
      const abort = new AbortController();
      const cycles = [];
      for await (const s of robot.watchState({ intervalS: 0.01, signal: abort.signal })) {
        cycles.push(s.cycle);
        if (cycles.length === 5) abort.abort();
        assert.ok(cycles.length <= 5, "a state after the abort");
      }
      assert.equal(cycles.length, 5);
      for (let i = 1; i < 5; i++) assert.ok(cycles[i] > cycles[i - 1], `cycles ${cycles}`);
      // Breaking out of the loop ends it too.
      let n = 0;
      for await (const s of robot.watchState({ intervalS: 0.01 })) {
        assert.ok(s.time);
        if (++n === 3) break;
      }
      assert.equal(n, 3);
    });

    test("a Cartesian jog moves along +x while fed and comes to rest after end()", async () => {
      const lease = await robot.lease(`ts-${protocol}`);
      try {
        await robot.enable();
        await robot.moveLine(0, -155);
        const jog = await robot.jog({ fractions: [0.5, 0] });
        await until("the jog to move 5 mm along +x", async () => (await robot.state()).tool.xMm > 5);
        assert.equal(jog.error, null);
        const moving = await robot.state();
        assert.equal(moving.activeJogId, jog.jogId);
        assert.ok(Math.abs(moving.tool.yMm + 155) < 0.05, `y ${moving.tool.yMm}`);
        const summary = await jog.end();
        assert.equal(summary.endReason, "client ended the jog");
        // An ended session refuses commands instead of answering with its last, stale state.
        await assert.rejects(jog.set(0.5, 0), (e) => {
          assert.ok(e instanceof d2.StateError, String(e));
          assert.match(e.message, new RegExp(`jog ${jog.jogId} has ended`));
          return true;
        });
        await assert.rejects(jog.stop(), d2.StateError);
        assert.ok(summary.commands >= 2n, `${summary.commands} commands`);
        const rest = await until("rest", async () => { const s = await robot.state(); return atRest(s) && s; });
        assert.ok(Math.abs(summary.finalTool.xMm - rest.tool.xMm) < 0.05);
        assert.ok(rest.tool.xMm > 5);
        // Joint mode: +axis 2 turns theta4 up.
        const t4 = rest.measuredJoints.theta4Rad;
        const joint = await robot.jog({ mode: "joint" });
        await joint.set(0, 0.5);
        await until("theta4 to rise", async () => (await robot.state()).measuredJoints.theta4Rad > t4 + 0.02);
        await joint.end();
        await until("rest", async () => atRest(await robot.state()));
      } finally {
        await lease.release();
      }
    });

    test("a jog fed less often than its deadman brakes; the session then rejects with DEADMAN_TIMEOUT", async () => {
      const lease = await robot.lease(`ts-${protocol}`);
      try {
        await robot.enable();
        // A keep-alive every 5 s against the 200 ms deadman: a stalled client.
        const jog = await robot.jog({ fractions: [0.3, 0], periodMs: 5000 });
        assert.ok(jog.deadmanTimeoutS > 0 && jog.deadmanTimeoutS < 5, `deadman ${jog.deadmanTimeoutS} s`);
        await until("the deadman to end the jog", async () => (await robot.state()).activeJogId === 0n);
        await assert.rejects(jog.set(0.3, 0), (e) => {
          assert.ok(e instanceof d2.InterruptedError, e.message);
          assert.equal(e.reason, d2.ErrorReason.DEADMAN_TIMEOUT);
          assert.equal(Number(e.limit), jog.deadmanTimeoutS * 1000);
          return true;
        });
        assert.equal(jog.error?.reason, d2.ErrorReason.DEADMAN_TIMEOUT);
        const summary = await jog.end();
        assert.match(summary.endReason, /deadman/);
      } finally {
        await lease.release();
      }
    });
  });
}
