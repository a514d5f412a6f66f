// The Connect transport to d2deltad's HTTP listener (docs/api.md; issue 18):
// JSON bodies with the proto field names (what curl users and the server's
// logs see), GET for the methods marked NO_SIDE_EFFECTS, and the bearer
// token in the Authorization header (no cookies, so no CSRF).
import type { Interceptor, Transport } from "@connectrpc/connect";
import { createConnectTransport } from "@connectrpc/connect-web";

/** The token, or a function asked on every call (so a new login needs no new transport). */
export type TokenSource = string | (() => string);

export interface TransportOptions {
  /** The server's HTTP origin, e.g. "http://127.0.0.1:8080" (or the page's own, location.origin). */
  baseUrl: string;
  /** Empty or unset: no Authorization header (a server with authentication off). */
  token?: TokenSource;
  /** GET for side-effect-free methods (default true). */
  useHttpGet?: boolean;
  /** application/proto instead of JSON (default false). */
  binary?: boolean;
  /** Another fetch (tests; Node before 18). */
  fetch?: typeof globalThis.fetch;
  /** Interceptors run after the token's. */
  interceptors?: Interceptor[];
}

/** Adds `Authorization: Bearer TOKEN` to every request, unless the token is empty. */
export function bearerInterceptor(token: TokenSource): Interceptor {
  return (next) => async (req) => {
    const t = typeof token === "function" ? token() : token;
    if (t !== "") req.header.set("Authorization", `Bearer ${t}`);
    return next(req);
  };
}

/** The token's interceptor, then the caller's. */
export function interceptorsOf(options: { token?: TokenSource; interceptors?: Interceptor[] }): Interceptor[] {
  const interceptors: Interceptor[] = [];
  if (options.token !== undefined) interceptors.push(bearerInterceptor(options.token));
  interceptors.push(...(options.interceptors ?? []));
  return interceptors;
}

/** The Connect transport over fetch (browsers, Node 18+); @d2delta/client/node adds gRPC. */
export function createTransport(options: TransportOptions): Transport {
  const interceptors = interceptorsOf(options);
  return createConnectTransport({
    baseUrl: options.baseUrl,
    useBinaryFormat: options.binary ?? false,
    useHttpGet: options.useHttpGet ?? true,
    jsonOptions: { useProtoFieldName: true },
    interceptors,
    ...(options.fetch ? { fetch: options.fetch } : {}),
  });
}
