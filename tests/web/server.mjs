// Helpers of the HMI's browser test: a d2deltad of the build under test on
// free loopback ports (gRPC and HTTP), and unary Connect calls from Node.
import { spawn } from "node:child_process";
import { mkdtempSync, rmSync, writeFileSync } from "node:fs";
import { createHash } from "node:crypto";
import { tmpdir } from "node:os";
import { join } from "node:path";

/** Starts d2deltad with --http-listen 127.0.0.1:0; resolves once both listeners are up. */
export async function startServer({ binary, webRoot, args = [], httpListen = "127.0.0.1:0" }) {
  const stateDir = mkdtempSync(join(tmpdir(), "d2delta-web-"));
  const proc = spawn(binary, ["--listen", "127.0.0.1:0", "--state-dir", stateDir,
    "--http-listen", httpListen, "--web-root", webRoot, ...args],
    { stdio: ["ignore", "pipe", "pipe"] });
  let out = "", err = "";
  proc.stderr.on("data", (d) => { err += d; });
  const ready = new Promise((resolve, reject) => {
    proc.stdout.on("data", (d) => {
      out += d;
      const grpc = /d2deltad listening on (\S+)/.exec(out);
      const http = /d2deltad http listening on (http:\/\/\S+?)\/?\s/.exec(out);
      if (grpc && http) resolve({ grpc: grpc[1], url: http[1] });
    });
    proc.on("exit", (code) => reject(new Error(`d2deltad exited (${code}) before listening:\n${err}`)));
  });
  // A hang guard only: a start that takes this long is broken.
  const timer = setTimeout(() => proc.kill("SIGKILL"), 30000);
  const { grpc, url } = await ready.finally(() => clearTimeout(timer));
  return {
    grpc, url, stateDir, proc,
    stderr: () => err,
    async stop() {
      if (proc.exitCode === null) {
        const exited = new Promise((r) => proc.once("exit", r));
        proc.kill("SIGTERM");
        await exited;
      }
      rmSync(stateDir, { recursive: true, force: true });
    },
  };
}

export class CallError extends Error {
  constructor(method, status, body) {
    super(`${method}: HTTP ${status}: ${JSON.stringify(body)}`);
    this.status = status;
    this.body = body;
  }
}

/** A unary Connect call with a JSON body (proto field names). */
export async function call(url, service, method, body = {}, token = "") {
  const headers = { "content-type": "application/json" };
  if (token) headers.authorization = `Bearer ${token}`;
  const r = await fetch(`${url}/d2delta.v1.${service}/${method}`,
    { method: "POST", headers, body: JSON.stringify(body) });
  const text = await r.text();
  const json = text ? JSON.parse(text) : {};
  if (r.status !== 200) throw new CallError(`${service}.${method}`, r.status, json);
  return json;
}

/** A field of a JSON message by its proto name, also when sent as lowerCamelCase; proto3 JSON omits defaults. */
export function f(message, name, fallback = 0) {
  if (message == null) return fallback;
  const camel = name.replace(/_([a-z0-9])/g, (_, c) => c.toUpperCase());
  return message[name] ?? message[camel] ?? fallback;
}

export async function robotState(url, token = "") {
  return f(await call(url, "MotionService", "GetRobotState", {}, token), "state", {});
}

export const tool = (s) => ({ x: f(f(s, "tool", {}), "x_mm"), y: f(f(s, "tool", {}), "y_mm") });
export const speed = (s) => {
  const v = f(s, "tool_velocity", {});
  return Math.hypot(f(v, "vx_mm_per_s"), f(v, "vy_mm_per_s"));
};

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Polls until pred() is truthy; the timeout is a hang guard, not a bound under test. */
export async function until(what, pred, { timeoutMs = 20000, everyMs = 50 } = {}) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await pred();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await sleep(everyMs);
  }
}

/** A tokens file (docs/security.md: SHA-256 of each token) and a config that turns authentication on. */
export function authConfig(dir, tokens) {
  const lines = ["tokens:"];
  for (const [name, role, token] of tokens) {
    lines.push(`  - name: ${name}`, `    role: ${role}`,
      `    sha256: ${createHash("sha256").update(token).digest("hex")}`);
  }
  const tokensFile = join(dir, "tokens.yaml");
  writeFileSync(tokensFile, lines.join("\n") + "\n");
  const config = join(dir, "d2deltad.yaml");
  writeFileSync(config, `auth:\n  tokens_file: ${tokensFile}\n`);
  return config;
}
