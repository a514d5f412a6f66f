// The service clients of this page, over Connect to the server that served
// it (same origin: no CORS), with the login's token on every call.
import { createClient, type Client } from "@connectrpc/connect";
import {
  CalibrationService, CellService, MotionService, RobotService,
  WorkspaceService, createTransport,
} from "@d2delta/client";

// sessionStorage: the token lives as long as the tab, never in a cookie
// (so no CSRF) and never shared with another tab's login.
const TOKEN_KEY = "d2delta.token";

export function getToken(): string {
  return sessionStorage.getItem(TOKEN_KEY) ?? "";
}

export function setToken(token: string | null): void {
  if (token === null) sessionStorage.removeItem(TOKEN_KEY);
  else sessionStorage.setItem(TOKEN_KEY, token);
}

/** The API's base: the page's directory, so that a proxy may serve the HMI under a path. */
function baseUrl(): string {
  const u = new URL(".", location.href);
  return u.href.replace(/\/$/, "");
}

const transport = createTransport({ baseUrl: baseUrl(), token: getToken });

export const robot: Client<typeof RobotService> = createClient(RobotService, transport);
export const motion: Client<typeof MotionService> = createClient(MotionService, transport);
export const workspace: Client<typeof WorkspaceService> = createClient(WorkspaceService, transport);
export const cell: Client<typeof CellService> = createClient(CellService, transport);
export const calibration: Client<typeof CalibrationService> =
  createClient(CalibrationService, transport);
