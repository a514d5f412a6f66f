// @d2delta/client as a package: its manifest (one version source, the
// licence, both entry points), the tarball's contents (the generated code
// inside it, nothing pointing into the build tree), and a consumer project
// that installs the tarball and type-checks against it.
import { test, describe } from "node:test";
import assert from "node:assert/strict";
import { execFileSync } from "node:child_process";
import { readFileSync } from "node:fs";
import { join } from "node:path";
import { PACKAGE, ROOT, TARBALL, VERSION, compileInProject, consumerProject, skipUnlessBuilt } from "./package.mjs";

const source = JSON.parse(readFileSync(join(ROOT, "client", "ts", "package.json"), "utf8"));
const skipPackage = skipUnlessBuilt(["package"]);

test("package.json: the version is VERSION's, the licence the repository's", { skip: skipPackage }, () => {
  // One version source: the source manifest has none, the packed one VERSION's.
  assert.equal(source.version, undefined);
  const manifest = JSON.parse(readFileSync(join(PACKAGE, "package.json"), "utf8"));
  assert.equal(manifest.version, VERSION);
  assert.deepEqual({ ...manifest, version: undefined }, { ...source, version: undefined });
  assert.equal(manifest.license, "Apache-2.0");
  assert.match(readFileSync(join(ROOT, "LICENSE"), "utf8"), /Apache License\s+Version 2\.0/);
  assert.equal(manifest.name, "@d2delta/client");
  // No repository URL: the project has no public address yet.
  assert.ok(manifest.description, "description");
  // The browser entry point must not be the Node one (node:http2 in a bundle).
  assert.equal(manifest.exports["."].default, "./dist/index.js");
  assert.equal(manifest.exports["./node"].node, "./dist/node.js");
  assert.equal(manifest.exports["./node"].default, undefined);
  assert.equal(manifest.types, "./dist/index.d.ts");
});

describe("the tarball", { skip: skipUnlessBuilt(["package"]) }, () => {
  const files = () => execFileSync("tar", ["-tzf", TARBALL], { encoding: "utf8" }).trim().split("\n");

  test("holds the compiled entry points, their types and the generated code", () => {
    const names = new Set(files());
    for (const f of ["package.json", "LICENSE", "README.md", "dist/index.js", "dist/index.d.ts",
      "dist/node.js", "dist/node.d.ts", "dist/gen/d2delta/v1/motion_service_pb.js",
      "dist/gen/d2delta/v1/error_reason_pb.d.ts", "dist/gen/google/rpc/error_details_pb.js"]) {
      assert.ok(names.has(`package/${f}`), `${f} in ${TARBALL}`);
    }
    assert.ok(![...names].some((n) => n.endsWith(".ts") && !n.endsWith(".d.ts")), "no TypeScript sources");
  });

  test("imports nothing outside itself but its dependencies", () => {
    const dir = consumerProject();
    const deps = new Set(Object.keys(source.dependencies));
    const js = execFileSync("find", [join(dir, "node_modules", "@d2delta", "client", "dist"), "-name", "*.js"],
      { encoding: "utf8" }).trim().split("\n");
    for (const file of js) {
      for (const [, spec] of readFileSync(file, "utf8").matchAll(/from "([^"]+)"/g)) {
        if (spec.startsWith(".") || spec.startsWith("node:")) continue;
        const pkg = spec.startsWith("@") ? spec.split("/").slice(0, 2).join("/") : spec.split("/")[0];
        assert.ok(deps.has(pkg), `${file} imports ${spec}, not a dependency`);
      }
    }
  });

  test("a consumer project type-checks against it (strict, with the package's .d.ts checked)", () => {
    const dir = consumerProject();
    compileInProject(dir, {
      "use.ts": [
        'import { Robot, createTransport, OutOfRangeError, type RobotState } from "@d2delta/client";',
        'import { createTransport as nodeTransport } from "@d2delta/client/node";',
        'const robot: Robot = new Robot(createTransport({ baseUrl: "http://127.0.0.1:8080" }));',
        'const grpc = new Robot(nodeTransport({ protocol: "grpc" }));',
        "export async function f(): Promise<RobotState | undefined> {",
        "  try { await robot.moveLine(1, 2, { wait: false }); } catch (e) { if (e instanceof OutOfRangeError) return undefined; }",
        "  return grpc.state();",
        "}",
      ].join("\n"),
    });
    // And a type error is one: the check is not vacuous.
    assert.throws(() => compileInProject(consumerProject(), {
      "bad.ts": 'import { Robot } from "@d2delta/client";\nexport const n: number = new Robot(0 as never).fk(0, 0);\n',
    }), /TS2322/);
  });
});
