// The Node transports' unary deadline (createTransport's timeoutS, default
// 10 s as the Python and C++ clients' and d2ctl's): a unary call to a server
// that accepts the connection and never answers fails with DeadlineError
// instead of hanging; a stream gets no total deadline (it runs on well past
// the unary one against a real d2deltad). Truth: the documented contract
// (docs/getting-started-typescript.md); the timeouts below guard hangs only.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { createServer } from "node:net";
import { D2DELTAD, WEB, importPackage, skipUnlessBuilt, startServer } from "./package.mjs";

const skip = skipUnlessBuilt();

// Accepts TCP connections and never sends a byte.
function silentServer() {
  const sockets = new Set();
  const server = createServer((socket) => {
    sockets.add(socket);
    socket.on("close", () => sockets.delete(socket));
  });
  return new Promise((resolve) => server.listen(0, "127.0.0.1", () => resolve({
    port: server.address().port,
    close: () => { for (const s of sockets) s.destroy(); server.close(); },
  })));
}

describe("unary deadline of createTransport", { skip }, () => {
  let d2, silent, server;

  before(async () => {
    d2 = await importPackage();
    silent = await silentServer();
    server = await startServer({ binary: D2DELTAD, webRoot: WEB });
  });

  after(async () => {
    silent?.close();
    await server?.stop();
  });

  for (const protocol of ["connect", "grpc"]) {
    test(`${protocol}: a server that never answers gives DeadlineError`, { timeout: 20000 }, async () => {
      const address = `127.0.0.1:${silent.port}`;
      const robot = new d2.Robot(d2.createTransport(protocol === "grpc"
        ? { protocol, target: address, timeoutS: 0.3 } : { protocol, baseUrl: `http://${address}`, timeoutS: 0.3 }));
      await assert.rejects(robot.info(), (e) => {
        assert.ok(e instanceof d2.DeadlineError, `${e?.constructor?.name}: ${e?.message}`);
        return true;
      });
    });

    test(`${protocol}: a state stream is not cut by the unary deadline`, { timeout: 20000 }, async () => {
      const robot = new d2.Robot(d2.createTransport(protocol === "grpc"
        ? { protocol, target: server.grpc, timeoutS: 0.2 } : { protocol, baseUrl: server.url, timeoutS: 0.2 }));
      const controller = new AbortController();
      const started = Date.now();
      let states = 0;
      for await (const s of robot.watchState({ intervalS: 0.02, signal: controller.signal })) {
        assert.ok(s.cycle > 0n);
        states += 1;
        // Five unary deadlines later, still streaming.
        if (Date.now() - started > 1000) controller.abort();
      }
      assert.ok(Date.now() - started > 1000, `the stream ended after ${Date.now() - started} ms`);
      assert.ok(states >= 5, `${states} states`);
      // And a unary call on the same transport still answers in time.
      assert.equal((await robot.info()).build.version.length > 0, true);
    });
  }

  test("timeoutS must be in [0, 2147483] s", async () => {
    for (const timeoutS of [-1, Number.NaN, Number.POSITIVE_INFINITY, 3e6]) {
      assert.throws(() => d2.createTransport({ timeoutS }), (e) => {
        assert.ok(e instanceof RangeError);
        assert.match(e.message, /timeoutS = .* must be in \[0, 2147483\]/);
        return true;
      });
    }
    assert.equal(d2.DEFAULT_TIMEOUT_S, 10);
  });
});
