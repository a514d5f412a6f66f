// Helpers of the @d2delta/client tests: where the build put the package,
// the tarball and d2deltad; a consumer project with the tarball installed
// the way `npm install ./d2delta-client-VERSION.tgz` lays it out (without
// the registry: its dependencies are links to the repository's
// node_modules, the versions package-lock.json pins).
import { execFileSync } from "node:child_process";
import { existsSync, mkdirSync, mkdtempSync, readFileSync, symlinkSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

export const ROOT = resolve(dirname(fileURLToPath(import.meta.url)), "..", "..");
export const BUILD = resolve(process.env.D2DELTA_BUILD_DIR ?? join(ROOT, "build"));
export const D2DELTAD = process.env.D2DELTA_D2DELTAD ?? join(BUILD, "bin", "d2deltad");
export const WEB = join(BUILD, "web");
export const VERSION = readFileSync(join(ROOT, "VERSION"), "utf8").trim();
export const PACKAGE = join(BUILD, "ts", "package");
export const TARBALL = join(BUILD, "ts", `d2delta-client-${VERSION}.tgz`);

/** The node --test skip option: false, or what is missing (CI=true: an error instead). */
export function skipUnlessBuilt(needs = ["server", "package"]) {
  const what = {
    server: [D2DELTAD, "d2deltad (the build)"],
    package: [TARBALL, "the npm package (the build's d2delta_ts_package target)"],
  };
  const missing = needs.map((n) => what[n]).filter(([p]) => !existsSync(p)).map(([, w]) => w);
  if (missing.length && process.env.CI === "true") {
    throw new Error(`missing: ${missing.join(", ")} (CI=true: failing instead of skipping)`);
  }
  return missing.length ? `missing: ${missing.join(", ")}` : false;
}

/** The built package's Node entry point (dist/node.js), as a user imports @d2delta/client/node. */
export function importPackage() {
  return import(pathToFileURL(join(PACKAGE, "dist", "node.js")).href);
}

/** Its browser entry point (dist/index.js: Connect over fetch), which Node 20 runs too. */
export function importBrowserEntry() {
  return import(pathToFileURL(join(PACKAGE, "dist", "index.js")).href);
}

/** The package's dependencies and Node's types, linked from the repository's node_modules. */
const LINKED = ["@bufbuild/protobuf", "@connectrpc/connect", "@connectrpc/connect-node",
  "@connectrpc/connect-web", "@types/node"];

/** A fresh project with the tarball unpacked into node_modules/@d2delta/client; returns its directory. */
export function consumerProject() {
  const dir = mkdtempSync(join(tmpdir(), "d2delta-ts-consumer-"));
  const installed = join(dir, "node_modules", "@d2delta", "client");
  mkdirSync(installed, { recursive: true });
  execFileSync("tar", ["-xzf", TARBALL, "-C", installed, "--strip-components=1"]);
  for (const name of LINKED) {
    mkdirSync(dirname(join(dir, "node_modules", name)), { recursive: true });
    symlinkSync(join(ROOT, "node_modules", name), join(dir, "node_modules", name));
  }
  writeFileSync(join(dir, "package.json"), JSON.stringify({ type: "module", private: true }));
  return dir;
}

/**
 * Compiles `sources` (name -> TypeScript) in `dir` with tsc --strict as a
 * user's project would (module resolution by the package's "exports"),
 * into dir/out; throws with tsc's output on a type error.
 */
export function compileInProject(dir, sources) {
  mkdirSync(join(dir, "src"), { recursive: true });
  for (const [name, text] of Object.entries(sources)) writeFileSync(join(dir, "src", name), text);
  writeFileSync(join(dir, "tsconfig.json"), JSON.stringify({
    compilerOptions: {
      target: "ES2022", module: "nodenext", moduleResolution: "nodenext", strict: true,
      types: ["node"], lib: ["ES2022", "DOM", "ESNext.Disposable"], rootDir: "src", outDir: "out",
      skipLibCheck: false,
    },
    include: ["src/*.ts"],
  }));
  try {
    execFileSync(join(ROOT, "node_modules", ".bin", "tsc"), ["-p", dir], { encoding: "utf8" });
  } catch (e) {
    throw new Error(`tsc failed:\n${e.stdout}${e.stderr}`);
  }
  return join(dir, "out");
}

/** Polls until pred() is truthy; the timeout is a hang guard, not a bound under test. */
export { until, sleep, startServer } from "../web/server.mjs";
