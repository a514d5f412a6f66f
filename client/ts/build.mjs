// Builds the npm package @d2delta/client into OUT_DIR (default
// build/ts/package) and packs it (OUT_DIR/../d2delta-client-VERSION.tgz):
//   1. stages client/ts/src with the generated code (scripts/gen-ts.sh's
//      GEN_DIR) inside it as src/gen, the "@d2delta/gen/" imports made
//      relative ("./gen/"), so the package carries its generated code;
//   2. tsc (strict) compiles the stage to OUT_DIR/dist: JavaScript for
//      Node 20 and bundlers, with .d.ts;
//   3. package.json (with VERSION as its version), README.md and the
//      repository's LICENSE beside it;
//      `npm pack` makes the tarball a user installs.
// The build calls it (web/CMakeLists.txt) after generating the code.
//
//   node client/ts/build.mjs OUT_DIR GEN_DIR
import { execFileSync } from "node:child_process";
import {
  copyFileSync, cpSync, mkdirSync, readdirSync, readFileSync, rmSync, writeFileSync,
} from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..", "..");
const out = resolve(process.argv[2] ?? join(root, "build", "ts", "package"));
const gen = resolve(process.argv[3] ?? join(root, "build", "ts", "gen"));
const stage = join(dirname(out), "package-stage");

// The version is VERSION's, written into the packed manifest: the source
// manifest has none, so there is no second place to keep in step.
const version = readFileSync(join(root, "VERSION"), "utf8").trim();
const source = JSON.parse(readFileSync(join(here, "package.json"), "utf8"));
if ("version" in source) {
  throw new Error(`client/ts/package.json has a version (${source.version}): the package's is VERSION's (${version})`);
}
const { name, ...rest } = source;
const manifest = { name, version, ...rest };

// A fresh stage and output each time: a removed source must not linger.
for (const dir of [stage, out]) rmSync(dir, { recursive: true, force: true });
mkdirSync(join(stage, "src"), { recursive: true });
for (const name of readdirSync(join(here, "src")).filter((n) => n.endsWith(".ts"))) {
  const text = readFileSync(join(here, "src", name), "utf8");
  writeFileSync(join(stage, "src", name), text.replaceAll('"@d2delta/gen/', '"./gen/'));
}
for (const dir of ["d2delta", "google"]) cpSync(join(gen, dir), join(stage, "src", "gen", dir), { recursive: true });

writeFileSync(join(stage, "tsconfig.json"), JSON.stringify({
  extends: join(here, "tsconfig.node.json"),
  compilerOptions: {
    noEmit: false, declaration: true, outDir: join(out, "dist"), rootDir: join(stage, "src"),
    // The generated code is checked by its generator, not by our stricter flags.
    noUnusedLocals: false, noUnusedParameters: false, paths: {},
  },
  include: [join(stage, "src", "**", "*.ts")],
}, null, 2));
execFileSync(join(root, "node_modules", ".bin", "tsc"), ["-p", join(stage, "tsconfig.json")], { stdio: "inherit" });

writeFileSync(join(out, "package.json"), JSON.stringify(manifest, null, 2) + "\n");
copyFileSync(join(here, "README.md"), join(out, "README.md"));
copyFileSync(join(root, "LICENSE"), join(out, "LICENSE"));
execFileSync("npm", ["pack", "--silent", "--pack-destination", dirname(out)], { cwd: out, stdio: ["ignore", "ignore", "inherit"] });
