// client/ts/examples as a user runs them: compiled (tsc --strict) in a
// project that installed the package's tarball, then run with Node against
// a real d2deltad over both transports. They exit 1 unless their results
// match paper-notes.
import { after, before, describe, test } from "node:test";
import assert from "node:assert/strict";
import { execFile } from "node:child_process";
import { readdirSync, readFileSync } from "node:fs";
import { join } from "node:path";
import { promisify } from "node:util";
import {
  D2DELTAD, ROOT, WEB, compileInProject, consumerProject, skipUnlessBuilt, startServer,
} from "./package.mjs";

const run = promisify(execFile);
const EXAMPLES = join(ROOT, "client", "ts", "examples");

describe("client/ts/examples", { skip: skipUnlessBuilt() }, () => {
  let server, out;

  before(async () => {
    const sources = Object.fromEntries(readdirSync(EXAMPLES).filter((n) => n.endsWith(".ts"))
      .map((n) => [n, readFileSync(join(EXAMPLES, n), "utf8")]));
    out = compileInProject(consumerProject(), sources);
    server = await startServer({ binary: D2DELTAD, webRoot: WEB });
  });

  after(async () => {
    await server?.stop();
  });

  for (const protocol of ["grpc", "connect"]) {
    test(`fk_ik over ${protocol}`, async () => {
      const env = { ...process.env, D2DELTA_TARGET: server.grpc, D2DELTA_HTTP_URL: server.url };
      const { stdout } = await run(process.execPath, [join(out, "fk_ik.js"), protocol], { env, timeout: 60000 });
      assert.match(stdout, /FK\(0\.2, -0\.1\) = \(-4\.801082059, -124\.382498598\) mm/);
      assert.match(stdout, /IK\(0, -300\): OUT_OF_RANGE: tool point \(x_mm = 0, y_mm = -300\) is beyond .*\(reason BEYOND_REACH/);
      assert.match(stdout, new RegExp(`TypeScript example \\(${protocol}\\): all results match paper-notes`));
    });
  }
});
