// @d2delta/client/node: everything of @d2delta/client plus transports over
// Node's http2 (@connectrpc/connect-node), the native gRPC protocol among
// them, reading the environment d2ctl reads: D2DELTA_TARGET (gRPC, else
// 127.0.0.1:50051), and D2DELTA_HTTP_URL (Connect, the default, else
// http://127.0.0.1:8080), D2DELTA_TOKEN, and for gRPC over TLS D2DELTA_TLS_CA, D2DELTA_TLS_CERT,
// D2DELTA_TLS_KEY, D2DELTA_TLS_SERVER_NAME (docs/security.md). A module of
// its own so that a browser bundle never pulls node:http2.
import { readFileSync } from "node:fs";
import type { Interceptor, Transport } from "@connectrpc/connect";
import { createGrpcTransport } from "@connectrpc/connect-node";
import { timeoutMsOf } from "./durations.js";
import { createTransport as createFetchTransport, interceptorsOf, type TokenSource } from "./transport.js";

export * from "./index.js";

export type Protocol = "connect" | "grpc";

export interface TlsOptions {
  /** PEM CA bundle the server's certificate is checked against. */
  ca?: string | Buffer;
  /** Client certificate and key (mutual TLS). */
  cert?: string | Buffer;
  key?: string | Buffer;
  /** The name checked in the server's certificate (default: the target's host). */
  serverName?: string;
}

export interface NodeTransportOptions {
  /** "connect" (default; d2deltad's HTTP port) or "grpc" (its gRPC port, HTTP/2). */
  protocol?: Protocol;
  /** Connect: the HTTP origin (default D2DELTA_HTTP_URL, else http://127.0.0.1:8080). */
  baseUrl?: string;
  /** gRPC: HOST:PORT (default D2DELTA_TARGET, else 127.0.0.1:50051). */
  target?: string;
  /** Default D2DELTA_TOKEN; empty: no Authorization header. */
  token?: TokenSource;
  /** gRPC over TLS (`{}`: the system's roots; default from D2DELTA_TLS_*, any of them set: TLS; none: plaintext). */
  tls?: TlsOptions;
  /** Connect: application/proto instead of JSON (default false). */
  binary?: boolean;
  interceptors?: Interceptor[];
  /**
   * Deadline of each unary call that sets none itself, s (default 10, as
   * the Python and C++ clients' and d2ctl's; 0: none). Streams (state
   * feed, jog) get no total deadline.
   */
  timeoutS?: number;
}

export const DEFAULT_HTTP_URL = "http://127.0.0.1:8080";
export const DEFAULT_TARGET = "127.0.0.1:50051";
/** The unary deadline of createTransport(), s (d2ctl's --timeout, Python's connect()). */
export const DEFAULT_TIMEOUT_S = 10;

/**
 * `inner` with a deadline on each unary call that has none: a call to a
 * server that stopped answering fails with DEADLINE_EXCEEDED instead of
 * hanging. A transport-wide defaultTimeoutMs would cut streams too.
 */
export function withUnaryDeadline(inner: Transport, timeoutS: number): Transport {
  // setTimeout's limit (about 24.8 days): a longer one would fire at once.
  const maxS = 2_147_483;
  if (!(Number.isFinite(timeoutS) && timeoutS >= 0 && timeoutS <= maxS)) {
    throw new RangeError(`timeoutS = ${timeoutS} must be in [0, ${maxS}] (0: no deadline)`);
  }
  if (timeoutS === 0) return inner;
  const timeoutMs = timeoutMsOf(timeoutS);  // at least 1 ms: 0 would mean "now"
  return {
    unary: (method, signal, callTimeoutMs, header, message, contextValues) =>
      inner.unary(method, signal, callTimeoutMs ?? timeoutMs, header, message, contextValues),
    stream: (method, signal, callTimeoutMs, header, input, contextValues) =>
      inner.stream(method, signal, callTimeoutMs, header, input, contextValues),
  };
}

function env(name: string): string | undefined {
  const v = process.env[name];
  return v === undefined || v === "" ? undefined : v;
}

/**
 * A client certificate without its key (or the key without its
 * certificate) is a configuration mistake, not a request for TLS without
 * mutual authentication: refuse it, naming both settings.
 */
function requireCertWithKey(hasCert: boolean, hasKey: boolean, certName: string, keyName: string): void {
  if (hasCert === hasKey) return;
  const [given, missing] = hasCert ? [certName, keyName] : [keyName, certName];
  throw new TypeError(`${given} is set but ${missing} is not: a client certificate (mutual TLS) ` +
    `needs both ${certName} and ${keyName}`);
}

/**
 * TLS as the environment asks for it: any D2DELTA_TLS_* setting turns it on
 * (D2DELTA_TLS_SERVER_NAME alone: TLS with the system's roots), so that a
 * partial setting never falls back to plaintext and sends the token in the
 * clear.
 */
function tlsFromEnv(): TlsOptions | undefined {
  const [caPath, certPath, keyPath, serverName] = ["D2DELTA_TLS_CA", "D2DELTA_TLS_CERT",
    "D2DELTA_TLS_KEY", "D2DELTA_TLS_SERVER_NAME"].map(env);
  if (caPath === undefined && certPath === undefined && keyPath === undefined && serverName === undefined) {
    return undefined;
  }
  requireCertWithKey(certPath !== undefined, keyPath !== undefined, "D2DELTA_TLS_CERT", "D2DELTA_TLS_KEY");
  return {
    ...(caPath ? { ca: readFileSync(caPath) } : {}),
    ...(certPath && keyPath ? { cert: readFileSync(certPath), key: readFileSync(keyPath) } : {}),
    ...(serverName ? { serverName } : {}),
  };
}

/**
 * A transport to d2deltad from Node: Connect (default) or gRPC over HTTP/2.
 * Connect goes through Node's fetch, as in a browser: connect-node's own
 * HTTP/1.1 transport streams request bodies chunked, which d2deltad's HTTP
 * listener refuses (501: a body needs its Content-Length, docs/http.md).
 */
export function createTransport(options: NodeTransportOptions = {}): Transport {
  return withUnaryDeadline(createTransportWithoutDeadline(options), options.timeoutS ?? DEFAULT_TIMEOUT_S);
}

function createTransportWithoutDeadline(options: NodeTransportOptions): Transport {
  const token = options.token ?? env("D2DELTA_TOKEN") ?? "";
  const extra = options.interceptors ? { interceptors: options.interceptors } : {};
  const protocol = options.protocol ?? "connect";
  if (protocol === "connect") {
    return createFetchTransport({
      baseUrl: options.baseUrl ?? env("D2DELTA_HTTP_URL") ?? DEFAULT_HTTP_URL,
      token, binary: options.binary ?? false, ...extra,
    });
  }
  if (protocol !== "grpc") {
    throw new RangeError(`protocol = ${JSON.stringify(protocol)} must be "connect" or "grpc"`);
  }
  const target = options.target ?? env("D2DELTA_TARGET") ?? DEFAULT_TARGET;
  if (options.tls) {
    requireCertWithKey(options.tls.cert !== undefined, options.tls.key !== undefined, "tls.cert", "tls.key");
  }
  const tls = options.tls ?? tlsFromEnv();
  return createGrpcTransport({
    baseUrl: `${tls ? "https" : "http"}://${target}`,
    interceptors: interceptorsOf({ token, ...extra }),
    ...(tls ? { nodeOptions: { ca: tls.ca, cert: tls.cert, key: tls.key,
      ...(tls.serverName ? { servername: tls.serverName } : {}) } } : {}),
  });
}
