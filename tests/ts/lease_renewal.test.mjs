// When the lease heartbeat of @d2delta/client retries a failed renewal and
// when it gives up, against a real d2deltad with renewals failed on
// purpose by an interceptor of the client (the server itself stays
// healthy): only the lease's own reasons and refused credentials end it at
// once; anything else is tried again until the lease would lapse, counted
// from before AcquireLease was sent.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { D2DELTAD, WEB, importPackage, skipUnlessBuilt, startServer, until } from "./package.mjs";

const skip = skipUnlessBuilt();

for (const protocol of ["connect", "grpc"]) {
  describe(`lease renewal failures over ${protocol}`, { skip }, () => {
    let server, d2, connect;

    before(async () => {
      d2 = await importPackage();
      connect = await import("@connectrpc/connect");
      server = await startServer({ binary: D2DELTAD, webRoot: WEB });
    });

    after(async () => {
      await server?.stop();
    });

    /**
     * A Robot whose RenewLease calls fail with `code` while faults.left > 0
     * (Infinity: all of them), without reaching the server, and whose
     * AcquireLease answer is held back faults.acquireDelayMs.
     */
    const robotWithFaults = (faults) => {
      const inject = (next) => async (request) => {
        if (request.method.name === "RenewLease" && faults.left > 0) {
          faults.left--;
          throw new connect.ConnectError("injected by the test", faults.code);
        }
        const response = await next(request);
        if (request.method.name === "AcquireLease" && faults.acquireDelayMs) {
          await new Promise((r) => setTimeout(r, faults.acquireDelayMs));
        }
        return response;
      };
      const where = protocol === "grpc" ? { target: server.grpc } : { baseUrl: server.url };
      return new d2.Robot(d2.createTransport({ protocol, ...where, interceptors: [inject] }));
    };

    /** The server's count of a lease the client stopped renewing: another client gets the lease. */
    const untilTheServerLetsItLapse = async () => {
      const other = new d2.Robot(d2.createTransport({ baseUrl: server.url }));
      const next = await until("the server's lapse", () => other.lease("ts-after-lapse").catch(() => null));
      await next.release();
    };

    test("the lease's life counts from before AcquireLease was sent, not from its answer", async () => {
      // The answer comes after the lease's whole life: by the server's count
      // it has lapsed, so the first failed renewal must not be retried.
      const faults = { left: Infinity, code: connect.Code.Unavailable, acquireDelayMs: 600 };
      const robot = robotWithFaults(faults);
      const lease = await robot.lease("ts-late-answer", { ttlS: 0.5 });
      try {
        await until("the lease lost", () => lease.lost !== null);
        assert.equal(lease.renewalRetries, 0, "a retry after the lease had lapsed by the server's count");
      } finally {
        await lease.release();
      }
    });

    for (const codeName of ["Internal", "ResourceExhausted", "Unknown", "FailedPrecondition"]) {
      test(`renewals failing with ${codeName} are tried again; the lease lives on`, async () => {
        const faults = { left: 3, code: connect.Code[codeName] };
        const robot = robotWithFaults(faults);
        const lease = await robot.lease(`ts-retry-${codeName}`, { ttlS: 0.5 });
        try {
          await until("two renewals after the faults", () => lease.lost !== null ||
            (faults.left === 0 && lease.renewals >= 2));
          assert.equal(lease.lost, null, String(lease.lost));
          assert.equal(lease.renewalRetries, 3);
          await robot.enable();  // the lease's id is still good
        } finally {
          await lease.release();
        }
      });
    }

    test("renewals that keep failing lose the lease once it would lapse: LEASE_EXPIRED, the last try its cause", async () => {
      const faults = { left: Infinity, code: connect.Code.Internal };
      const robot = robotWithFaults(faults);
      const lost = [];
      const lease = await robot.lease("ts-lapse", { ttlS: 0.5, onLost: (e) => lost.push(e) });
      try {
        await until("onLost", () => lost.length > 0);
        const [e] = lost;
        assert.ok(e instanceof d2.LeaseLostError, String(e));
        assert.equal(e.reason, d2.ErrorReason.LEASE_EXPIRED);
        assert.equal(e.reasonName, "LEASE_EXPIRED");
        assert.match(e.message, /no renewal was answered within its time to live/);
        assert.equal(e.cause.code, connect.Code.Internal);
        assert.equal(e.metadata.holder, "ts-lapse");
        assert.ok(lease.renewalRetries > 0);
        await assert.rejects(robot.enable(), (r) => r === e);
      } finally {
        await lease.release();
      }
      await untilTheServerLetsItLapse();
    });

    for (const codeName of ["Unauthenticated", "PermissionDenied"]) {
      test(`a renewal refused with ${codeName} ends the heartbeat at once`, async () => {
        const faults = { left: Infinity, code: connect.Code[codeName] };
        const robot = robotWithFaults(faults);
        const lease = await robot.lease(`ts-refused-${codeName}`, { ttlS: 0.5 });
        try {
          await until("the lease lost", () => lease.lost !== null);
          assert.ok(lease.lost instanceof d2.LeaseLostError);
          assert.equal(lease.lost.code, connect.Code[codeName]);
          assert.equal(lease.lost.cause.code, connect.Code[codeName]);
          assert.equal(lease.renewalRetries, 0);
        } finally {
          await lease.release();
        }
        // Only the client gave up (the faults are its own): the server holds the lease until it lapses.
        await untilTheServerLetsItLapse();
      });
    }
  });
}
