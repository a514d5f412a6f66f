// Whether the gRPC transport of @d2delta/client/node speaks TLS, without a
// d2deltad: a bare TCP listener reads the first bytes the client sends (a
// TLS handshake record starts with 0x16, plaintext HTTP/2 with its "PRI *"
// preface). Any D2DELTA_TLS_* setting or an explicit `tls` option must
// give TLS, never plaintext with the token in the clear; a certificate
// without its key, or a key without its certificate, is refused.
import { after, before, beforeEach, describe, test } from "node:test";
import assert from "node:assert/strict";
import { createServer } from "node:net";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { importPackage, skipUnlessBuilt } from "./package.mjs";

const TLS_VARIABLES = ["D2DELTA_TLS_CA", "D2DELTA_TLS_CERT", "D2DELTA_TLS_KEY", "D2DELTA_TLS_SERVER_NAME"];
const TLS_HANDSHAKE_RECORD = 0x16;

describe("gRPC transport: TLS or plaintext", { skip: skipUnlessBuilt(["package"]) }, () => {
  let d2, listener, target, dir, saved;
  let firstBytes = [];

  before(async () => {
    d2 = await importPackage();
    saved = Object.fromEntries(TLS_VARIABLES.map((n) => [n, process.env[n]]));
    dir = mkdtempSync(join(tmpdir(), "d2delta-ts-tls-"));
    // Read by the factory only; never used for a handshake here.
    writeFileSync(join(dir, "client.pem"), "not parsed\n");
    listener = createServer((socket) => socket.once("data", (bytes) => {
      firstBytes.push(bytes);
      socket.destroy();
    }));
    await new Promise((r) => listener.listen(0, "127.0.0.1", r));
    target = `127.0.0.1:${listener.address().port}`;
  });

  after(() => {
    listener?.close();
    for (const [n, v] of Object.entries(saved ?? {})) {
      if (v === undefined) delete process.env[n]; else process.env[n] = v;
    }
    if (dir) rmSync(dir, { recursive: true, force: true });
  });

  beforeEach(() => {
    for (const n of TLS_VARIABLES) delete process.env[n];
    firstBytes = [];
  });

  /** The first byte a call over this transport options' gRPC transport sends. */
  const firstByteSent = async (options = {}) => {
    const robot = new d2.Robot(d2.createTransport({ protocol: "grpc", target, token: "secret", ...options }));
    await robot.info().catch(() => {});  // the listener hangs up: the call fails
    assert.equal(firstBytes.length, 1, "one connection");
    return firstBytes[0][0];
  };

  test("nothing set: plaintext (the probe tells them apart)", async () => {
    assert.notEqual(await firstByteSent(), TLS_HANDSHAKE_RECORD);
  });

  test("D2DELTA_TLS_SERVER_NAME alone: TLS", async () => {
    process.env.D2DELTA_TLS_SERVER_NAME = "cell-7-pc";
    assert.equal(await firstByteSent(), TLS_HANDSHAKE_RECORD);
  });

  test("an explicit tls option, even empty: TLS", async () => {
    assert.equal(await firstByteSent({ tls: {} }), TLS_HANDSHAKE_RECORD);
    firstBytes = [];
    assert.equal(await firstByteSent({ tls: { serverName: "cell-7-pc" } }), TLS_HANDSHAKE_RECORD);
  });

  test("a certificate without its key or a key without its certificate is refused, naming both", () => {
    const pem = join(dir, "client.pem");
    const both = /D2DELTA_TLS_CERT.*D2DELTA_TLS_KEY/;
    process.env.D2DELTA_TLS_KEY = pem;
    assert.throws(() => d2.createTransport({ protocol: "grpc", target }), both);
    delete process.env.D2DELTA_TLS_KEY;
    process.env.D2DELTA_TLS_CERT = pem;
    assert.throws(() => d2.createTransport({ protocol: "grpc", target }), both);
    assert.throws(() => d2.createTransport({ protocol: "grpc", target, tls: { cert: "PEM" } }), /tls\.cert.*tls\.key/);
    assert.throws(() => d2.createTransport({ protocol: "grpc", target, tls: { key: "PEM" } }), /tls\.cert.*tls\.key/);
  });
});
