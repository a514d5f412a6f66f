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
  });
}
