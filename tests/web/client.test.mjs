// @d2delta/client (client/ts) from Node against a real d2deltad over
// Connect: bundled by esbuild from its TypeScript and the build's generated
// code, then the transport (JSON, GET for side-effect-free methods, binary
// too), a server stream, and the typed errors (reason and metadata from
// ErrorInfo) are checked.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { existsSync, mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";
import { authConfig, startServer } from "./server.mjs";

const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
const BUILD = resolve(process.env.D2DELTA_BUILD_DIR ?? join(ROOT, "build"));
const D2DELTAD = process.env.D2DELTA_D2DELTAD ?? join(BUILD, "bin", "d2deltad");
const GEN = join(BUILD, "ts", "gen");

const missing = [[D2DELTAD, "d2deltad (the build)"], [join(GEN, "stamp"), "the generated TypeScript (the build's d2delta_web target)"]]
  .filter(([p]) => !existsSync(p)).map(([, what]) => what);
if (missing.length && process.env.CI === "true") {
  throw new Error(`missing: ${missing.join(", ")} (CI=true: failing instead of skipping)`);
}
const skip = missing.length ? `missing: ${missing.join(", ")}` : false;

async function bundleClient() {
  const esbuild = await import("esbuild");
  // In the build tree, whose node_modules (the repository's, or a link to
  // it) holds the one copy of the npm packages the bundle and this test share.
  const out = join(BUILD, "ts", "client-test", "client.mjs");
  await esbuild.build({
    entryPoints: [join(ROOT, "client", "ts", "src", "index.ts")],
    outfile: out, bundle: true, format: "esm", platform: "node", logLevel: "warning",
    external: ["@bufbuild/protobuf", "@bufbuild/protobuf/*", "@connectrpc/*"],
    plugins: [{
      name: "d2delta-gen",
      setup(b) {
        b.onResolve({ filter: /^@d2delta\/gen\// }, (args) => ({
          path: join(GEN, args.path.slice("@d2delta/gen/".length).replace(/\.js$/, ".ts")),
        }));
      },
    }],
  });
  const connect = await import("@connectrpc/connect");
  return { d2: await import(pathToFileURL(out).href), connect };
}

describe("@d2delta/client over Connect", { skip }, () => {
  let server, auth, d2, connect;

  before(async () => {
    ({ d2, connect } = await bundleClient());
    server = await startServer({ binary: D2DELTAD, webRoot: join(BUILD, "web") });
    const dir = mkdtempSync(join(tmpdir(), "d2delta-client-auth-"));
    auth = await startServer({ binary: D2DELTAD, webRoot: join(BUILD, "web"),
      args: ["--config", authConfig(dir, [["watcher", "observer", "tok-observer-0123456789"]])] });
  });

  after(async () => {
    await server?.stop();
    await auth?.stop();
  });

  for (const [name, options] of [["JSON, GET", {}], ["JSON, POST", { useHttpGet: false }], ["binary", { binary: true }]]) {
    test(`unary calls (${name}) and the typed messages`, async () => {
      const t = d2.createTransport({ baseUrl: server.url, ...options });
      const kin = connect.createClient(d2.KinematicsService, t);
      const r = await kin.inverseKinematics({ tool: { xMm: 10, yMm: -150 } });
      // paper-notes: IK of (10, -150), elbows out: theta1 = -0.367604772570, theta4 = 0.202245426175.
      const q = r.solutions[0].joints;
      assert.ok(Math.abs(q.theta1Rad + 0.367604772570) < 1e-9, `theta1 ${q.theta1Rad}`);
      assert.ok(Math.abs(q.theta4Rad - 0.202245426175) < 1e-9, `theta4 ${q.theta4Rad}`);
    });
  }

  test("errors carry their reason and metadata", async () => {
    const motion = connect.createClient(d2.MotionService, d2.createTransport({ baseUrl: server.url }));
    await assert.rejects(motion.enable({ leaseId: "" }), (e) => {
      const d = d2.describeError(e);
      assert.equal(d.codeName, "FAILED_PRECONDITION");
      assert.equal(d.reason, d2.ErrorReason.LEASE_REQUIRED);
      assert.equal(d.reasonName, "LEASE_REQUIRED");
      assert.match(d2.formatError(e), /^FAILED_PRECONDITION: .*\(reason LEASE_REQUIRED/);
      return true;
    });
    const kin = connect.createClient(d2.KinematicsService, d2.createTransport({ baseUrl: server.url }));
    await assert.rejects(kin.inverseKinematics({ tool: { xMm: 0, yMm: -300 } }), (e) => {
      assert.equal(d2.reasonOf(e), d2.ErrorReason.BEYOND_REACH);
      return true;
    });
  });

  test("a server stream", async () => {
    const motion = connect.createClient(d2.MotionService, d2.createTransport({ baseUrl: server.url }));
    const abort = new AbortController();
    let n = 0, last = 0n;
    try {
      for await (const r of motion.streamState({}, { signal: abort.signal })) {
        assert.ok(r.state.cycle >= last);
        last = r.state.cycle;
        if (++n === 5) abort.abort();
      }
    } catch (e) {
      if (!abort.signal.aborted) throw e;
    }
    assert.equal(n, 5);
  });

  test("the token and the roles", async () => {
    const info = (token) => connect.createClient(d2.RobotService,
      d2.createTransport({ baseUrl: auth.url, ...(token === undefined ? {} : { token }) })).getRobotInfo({});
    await assert.rejects(info(undefined), (e) => d2.reasonOf(e) === d2.ErrorReason.TOKEN_MISSING);
    await assert.rejects(info("wrong"), (e) => d2.reasonOf(e) === d2.ErrorReason.TOKEN_INVALID);
    assert.ok((await info(() => "tok-observer-0123456789")).geometry);
    const motion = connect.createClient(d2.MotionService,
      d2.createTransport({ baseUrl: auth.url, token: "tok-observer-0123456789" }));
    await assert.rejects(motion.acquireLease({ holder: "x" }), (e) => {
      const d = d2.describeError(e);
      assert.equal(d.reason, d2.ErrorReason.ROLE_INSUFFICIENT);
      assert.equal(d.metadata.required_role, "operator");
      return true;
    });
    assert.equal(d2.minimumRole(d2.MotionService.method.acquireLease), d2.Role.OPERATOR);
    assert.equal(d2.mayCall(d2.Role.OBSERVER, d2.MotionService.method.stop), true);
    assert.equal(d2.mayCall(d2.Role.OPERATOR, d2.CalibrationService.method.applyCalibration), false);
  });
});
