// The lease heartbeat of @d2delta/client against a real d2deltad, over
// both transports: a short lease stays alive through several times its
// time to live (counted renewals, no clock), and a lost one (taken over by
// another client, or the server frozen by SIGSTOP past the lease's life) is
// reported through onLost, after which a call that needs it rejects with
// LeaseLostError without reaching the server.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { D2DELTAD, WEB, importPackage, skipUnlessBuilt, startServer, until } from "./package.mjs";

const skip = skipUnlessBuilt();

for (const protocol of ["connect", "grpc"]) {
  describe(`lease heartbeat over ${protocol}`, { skip }, () => {
    let server, d2, transport;

    before(async () => {
      d2 = await importPackage();
      server = await startServer({ binary: D2DELTAD, webRoot: WEB });
      transport = d2.createTransport(protocol === "grpc"
        ? { protocol, target: server.grpc } : { protocol, baseUrl: server.url });
    });

    after(async () => {
      if (server) process.kill(server.proc.pid, "SIGCONT");
      await server?.stop();
    });

    test("renewals keep a 0.5 s lease alive through three times its life", async () => {
      const robot = new d2.Robot(transport);
      const lost = [];
      const lease = await robot.lease("ts-heartbeat", { ttlS: 0.5, onLost: (e) => lost.push(e) });
      try {
        assert.equal(lease.ttlS, 0.5);
        // Every ttl/3: nine renewals span three lives of the lease.
        await until("nine renewals", () => lease.renewals >= 9);
        assert.deepEqual(lost, []);
        assert.equal((await robot.state()).leaseHolder, "ts-heartbeat");
        await robot.enable();  // the lease's id is still good
      } finally {
        await lease.release();
      }
      assert.equal((await robot.state()).leaseHolder, "");
      assert.deepEqual(lost, []);
    });

    test("disposing of a lease releases it (await using)", async () => {
      const robot = new d2.Robot(transport);
      const lease = await robot.lease("ts-dispose");
      assert.equal(robot.currentLease, lease);
      assert.equal((await robot.state()).leaseHolder, "ts-dispose");
      await lease[Symbol.asyncDispose]();
      assert.equal((await robot.state()).leaseHolder, "");
      assert.equal(robot.currentLease, null);
      // Without a lease the next move is refused by the server, not by a stale id.
      await assert.rejects(robot.moveLine(0, -150), (e) => e.reason === d2.ErrorReason.LEASE_REQUIRED);
    });

    test("a lease taken over by another client is reported and refuses the next call", async () => {
      const robot = new d2.Robot(transport);
      const lost = [];
      const lease = await robot.lease("ts-victim", { ttlS: 0.5, onLost: (e) => lost.push(e) });
      const admin = new d2.Robot(transport);
      const taken = await admin.lease("ts-admin", { takeOver: true });
      try {
        assert.equal(taken.previousHolder, "ts-victim");
        await until("onLost", () => lost.length > 0);
        assert.equal(lost.length, 1);
        assert.ok(lost[0] instanceof d2.LeaseLostError);
        assert.equal(lost[0].reason, d2.ErrorReason.LEASE_TAKEN);
        assert.equal(lost[0].metadata.holder, "ts-admin");
        assert.equal(lease.lost, lost[0]);
        await assert.rejects(robot.enable(), (e) => e === lost[0]);
        await admin.enable();  // the new holder's lease works
      } finally {
        await lease.release();
        await taken.release();
      }
      assert.equal(lost.length, 1, "onLost once");
    });

    test("a server frozen past the lease's life loses it; the next call rejects at once", async () => {
      const robot = new d2.Robot(transport);
      const lost = [];
      const lease = await robot.lease("ts-frozen", { ttlS: 0.5, onLost: (e) => lost.push(e) });
      await until("a first renewal", () => lease.renewals >= 1);
      process.kill(server.proc.pid, "SIGSTOP");
      try {
        await until("onLost", () => lost.length > 0);
      } finally {
        process.kill(server.proc.pid, "SIGCONT");
      }
      assert.ok(lost[0] instanceof d2.LeaseLostError, String(lost[0]));
      // The renewal timed out or found the server unavailable until the lease would have lapsed.
      assert.ok(["DEADLINE_EXCEEDED", "UNAVAILABLE"].includes(lost[0].codeName), lost[0].message);
      // The client saw the lapse itself: LEASE_EXPIRED, the last try kept as the cause.
      assert.equal(lost[0].reason, d2.ErrorReason.LEASE_EXPIRED);
      assert.equal(lost[0].cause.codeName, lost[0].codeName);
      assert.match(lost[0].message, /lease .* of ts-frozen \(ttl 0\.5 s\) lost/);
      await assert.rejects(robot.enable(), d2.LeaseLostError);
      await lease.release();
      // The server's own count agrees: the lease lapsed, another client gets it.
      const next = await new d2.Robot(transport).lease("ts-after");
      await next.release();
    });
  });
}
