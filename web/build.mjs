// Bundles the HMI into OUT_DIR (default build/web): index.html, app.js and
// app.css, relative URLs only, nothing from a CDN. The build calls it
// (web/CMakeLists.txt) after generating the TypeScript of the protos.
//
//   node web/build.mjs OUT_DIR [GEN_DIR]
import * as esbuild from "esbuild";
import { copyFileSync, mkdirSync, readdirSync, rmSync } from "node:fs";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, "..");
const out = resolve(process.argv[2] ?? join(root, "build", "web"));
const gen = resolve(process.argv[3] ?? join(root, "build", "ts", "gen"));
mkdirSync(out, { recursive: true });

const common = {
  bundle: true,
  minify: true,
  logLevel: "warning",
  // The build tree may lie outside the repository: its generated code and
  // this script find the npm packages in the repository's node_modules.
  nodePaths: [join(root, "node_modules")],
  absWorkingDir: root,
};

const js = await esbuild.build({
  ...common,
  metafile: true,
  entryPoints: { app: join(here, "src", "main.ts") },
  outdir: out,
  // Code only some pages need (uPlot, for the records) in chunks of its own.
  splitting: true,
  chunkNames: "chunk-[hash]",
  format: "esm",
  target: ["es2022"],
  alias: { "@d2delta/client": join(root, "client", "ts", "src", "index.ts") },
  plugins: [{
    // "@d2delta/gen/..." is the generated code (scripts/gen-ts.sh) of this build.
    name: "d2delta-gen",
    setup(b) {
      b.onResolve({ filter: /^@d2delta\/gen\// }, (args) => ({
        path: join(gen, args.path.slice("@d2delta/gen/".length).replace(/\.js$/, ".ts")),
      }));
    },
  }],
  legalComments: "none",
});
const chunks = new Set(Object.keys(js.metafile.outputs).map((p) => p.split("/").pop()));
await esbuild.build({
  ...common,
  entryPoints: [join(here, "app.css")],
  outfile: join(out, "app.css"),
});
copyFileSync(join(here, "index.html"), join(out, "index.html"));
// Chunks of earlier builds would linger: keep only those of this one.
for (const name of readdirSync(out)) {
  if (/^chunk-.*\.js$/.test(name) && !chunks.has(name)) rmSync(join(out, name));
}
