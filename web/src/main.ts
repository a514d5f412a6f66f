// The d2delta HMI: login, then the live view, the always-visible controls
// and the pages (points and moves, records, calibration). docs/hmi.md.
import { Role, describeError, roleName } from "@d2delta/client";
import { getToken, setToken, workspace } from "./api.js";
import { buildCalibration } from "./calibration_panel.js";
import { buildControls } from "./controls.js";
import { buildJogPad } from "./jog_pad.js";
import * as lease from "./lease.js";
import { startLiveView } from "./live_view.js";
import { showError } from "./messages.js";
import "./metrics.js";
import { buildMoves } from "./moves.js";
import { buildPoints, refreshPoints } from "./points.js";
import { buildRecords } from "./records.js";
import { checkLogin, LoginError, roleOf } from "./role.js";
import { onState, runStateStream, stopStateStream } from "./state_stream.js";
import { buildStatusPanel } from "./status_panel.js";
import { store } from "./store.js";
import { byId } from "./ui.js";

type Page = "moves" | "records" | "calibration";
let page: Page = "moves";
let started = false;

function showPage(p: Page, onOpen: Partial<Record<Page, () => void>>): void {
  page = p;
  for (const name of ["moves", "records", "calibration"] as const) {
    byId(`page-${name}`).hidden = name !== p;
    byId(`tab-${name}`).classList.toggle("active", name === p);
  }
  onOpen[p]?.();
}

async function loadWorkspace(): Promise<void> {
  // With the default margins (where motion may go) and without (the arms'
  // reach): the band between them is the singularity margins'.
  const [withMargins, raw] = await Promise.all([
    workspace.getWorkspaceBoundary({}),
    workspace.getWorkspaceBoundary({ ignoreMargins: true }),
  ]);
  store.workspace = {
    outer: withMargins.outer?.vertices ?? [],
    holes: withMargins.holes.map((h) => h.vertices),
    rawOuter: raw.outer?.vertices ?? [],
  };
  store.emit("info");
}

function startApp(): void {
  if (started) return;
  started = true;
  buildStatusPanel(byId("status-panel"));
  buildControls(byId("controls"));
  buildJogPad(byId("jog"));
  buildPoints(byId("points"));
  buildMoves(byId("moves"));
  const records = buildRecords(byId("page-records"));
  const cal = buildCalibration(byId("page-calibration"), () => page === "calibration");
  const onOpen = { records: () => void records.refresh(), calibration: () => void cal.refresh() };
  for (const p of ["moves", "records", "calibration"] as const) {
    byId(`tab-${p}`).addEventListener("click", () => showPage(p, onOpen));
  }
  showPage("moves", onOpen);
  onState(() => lease.onStateTick());
  startLiveView(byId<HTMLCanvasElement>("live"));
  void refreshPoints();
}

function showRole(): void {
  const r = byId("role");
  r.textContent = roleName(store.role);
  r.title = store.roleSource;
  r.dataset["role"] = roleName(store.role);
  // Said once in words too: a tooltip is not seen on a touch screen.
  const note = byId("role-note");
  note.hidden = store.role >= Role.ADMIN;
  note.textContent = store.role < Role.OPERATOR
    ? "Observer: this login may watch, plan and Stop; the other controls need an operator's token."
    : "Operator: applying calibrations, work frames and the tool offset need an admin's token.";
}

async function login(): Promise<boolean> {
  const error = byId("login-error");
  // The state stream starts beside the login's first call: the first live
  // frame waits for the slower of the two, not for both in turn.
  const streaming = !started;
  if (streaming) void runStateStream();
  try {
    const info = await checkLogin();
    store.info = info;
    byId("robot-name").textContent = `${info.backend} backend, ${info.build?.version ?? ""}`;
    byId("login").hidden = true;
    byId("app").hidden = false;
    // The live view first (the first frame needs only the geometry and a
    // state); the role and the workspace follow, and until the role is
    // known every gated control stays disabled.
    startApp();
    const answer = roleOf(info);
    void loadWorkspace().catch((e: unknown) => showError("GetWorkspaceBoundary", e));
    store.role = answer.role;
    store.roleSource = answer.source;
    showRole();
    store.emit("role");
    return true;
  } catch (e) {
    if (streaming) stopStateStream();
    byId("login").hidden = false;
    byId("app").hidden = true;
    error.textContent = e instanceof LoginError ? e.message : `cannot reach the server: ${describeError(e).message}`;
    return false;
  }
}

function wire(): void {
  byId<HTMLFormElement>("login-form").addEventListener("submit", (ev) => {
    ev.preventDefault();
    setToken(byId<HTMLInputElement>("token").value.trim());
    void login();
  });
  byId("logout").addEventListener("click", () => {
    // A new login starts from a clean page: no lease, no jog, no stream.
    void lease.release().catch(() => {}).finally(() => {
      setToken(null);
      location.reload();
    });
  });
  byId("last-error-close").addEventListener("click", () => { byId("last-error").hidden = true; });
  byId<HTMLInputElement>("token").value = getToken();
  window.addEventListener("unhandledrejection", (ev) => showError("unexpected", ev.reason));
}

wire();
void login();
