// The live state in words: controller state, fault, lease holder, speed
// override, following error, pose, and the stream's connection status.
import { ControllerState, type RobotState } from "@d2delta/client";
import { store } from "./store.js";
import { byId, el, fmt } from "./ui.js";

export function controllerStateName(s: ControllerState | undefined): string {
  switch (s) {
    case ControllerState.DISABLED: return "DISABLED";
    case ControllerState.IDLE: return "IDLE";
    case ControllerState.MOVING: return "MOVING";
    case ControllerState.STOPPING: return "STOPPING";
    case ControllerState.FAULT: return "FAULT";
    default: return "UNKNOWN";
  }
}

const fields = [
  ["state", "Controller"], ["fault", "Fault"], ["lease", "Lease holder"],
  ["override", "Speed override"], ["ferr", "Following error"], ["tool", "Tool o (mm)"],
  ["tcp", "TCP (mm)"], ["joints", "Joints (rad)"], ["speed", "Tool speed"],
  ["motion", "Motion / jog"], ["feedback", "Feedback"],
] as const;

type Field = (typeof fields)[number][0];
const cells = new Map<Field, HTMLElement>();

function set(f: Field, text: string, cls = ""): void {
  const c = cells.get(f)!;
  if (c.textContent !== text) c.textContent = text;
  if (c.className !== cls) c.className = cls;
}

function render(st: RobotState): void {
  const name = controllerStateName(st.controllerState);
  set("state", `${name}${st.enabled ? " (enabled)" : ""}`, `state-${name.toLowerCase()}`);
  byId("status-panel").dataset["state"] = name;
  const fault = [st.fault, st.faultWordText].filter((s) => s !== "").join("; ");
  set("fault", fault || "none", fault ? "bad" : "");
  const mine = store.lease !== null && st.leaseHolder === store.lease.holder;
  set("lease", st.leaseHolder ? `${st.leaseHolder}${mine ? " (this tab)" : ""}` : "nobody");
  set("override", `${fmt(st.speedOverridePercent, 0)} % (now ${fmt(st.effectiveSpeedOverridePercent, 0)} %)`);
  set("ferr", `${fmt(st.followingErrorRad * 1000, 3)} mrad`);
  set("tool", st.tool ? `${fmt(st.tool.xMm)}, ${fmt(st.tool.yMm)}` : "-");
  set("tcp", st.tcp ? `${fmt(st.tcp.xMm)}, ${fmt(st.tcp.yMm)}` : "-");
  const j = st.measuredJoints;
  set("joints", j ? `${fmt(j.theta1Rad, 4)}, ${fmt(j.theta4Rad, 4)}` : "-");
  const v = st.toolVelocity;
  set("speed", v ? `${fmt(Math.hypot(v.vxMmPerS, v.vyMmPerS), 1)} mm/s` : "-");
  const parts = [];
  if (st.activeMotionId !== 0n) parts.push(`motion ${st.activeMotionId}`);
  if (st.activeJogId !== 0n) parts.push(`jog ${st.activeJogId}${st.jogLimit ? ` held at ${st.jogLimit}` : ""}`);
  set("motion", parts.join(", ") || `none (last motion ${st.lastMotionId})`);
  set("feedback", st.feedbackValid ? "valid" : "LOST (last good values shown)", st.feedbackValid ? "" : "bad");
}

function renderConnection(): void {
  const c = byId("connection");
  c.textContent = store.connection === "live" ? "live" : store.connection;
  c.className = `conn conn-${store.connection}`;
  c.title = store.connectionDetail || "the state stream";
  c.dataset["connection"] = store.connection;
}

export function buildStatusPanel(root: HTMLElement): void {
  const table = el("table", { cls: "status" });
  for (const [key, label] of fields) {
    const cell = el("td", { text: "-" });
    cells.set(key, cell);
    table.append(el("tr", {}, el("th", { text: label }), cell));
  }
  root.append(table);
  let last = 0;
  store.on("state", () => {
    // Words need not change at 50 Hz: 10 Hz is enough to read.
    const now = performance.now();
    if (now - last < 100 || !store.state) return;
    last = now;
    render(store.state);
  });
  store.on("lease", () => store.state && render(store.state));
  store.on("connection", renderConnection);
  renderConnection();
}
