// The move form: line, arc, circle, path through points, joint moves and
// moves to taught points; Preview plans it (PlanMotion, nothing moves) and
// draws the plan on the map with its duration, peaks and margins; Execute
// runs that same spec; progress by unary GetMotion polls (the tab's one
// stream is the state's).
import { durationMs } from "@bufbuild/protobuf/wkt";
import {
  MotionOutcome, MotionPhase, MotionService, type MotionStatus, type PlanMotionResponse,
  type TaughtPoint,
} from "@d2delta/client";
import { motion } from "./api.js";
import { gate, refreshGates } from "./gates.js";
import * as lease from "./lease.js";
import { attempt, info } from "./messages.js";
import { execute, planRequest, type MoveSpec, type Planned } from "./move_spec.js";
import { setMoveTo } from "./points.js";
import { store } from "./store.js";
import { clear, el, fmt, numberField, readNumber, seconds } from "./ui.js";

type Kind = "linear" | "arc" | "circle" | "path" | "joints" | "point-linear" | "point-joints";

const kinds: [Kind, string][] = [
  ["linear", "Line to (x, y)"], ["arc", "Arc about a centre"], ["circle", "Full circle(s) about a centre"],
  ["path", "Path through points"], ["joints", "Joint move to (θ1, θ4)"],
  ["point-linear", "Line to a taught point"], ["point-joints", "Joint move to a taught point"],
];

let previewed: Planned | null = null;
let watched: bigint = 0n;
let polling = false;

const outcomeNames: Record<number, string> = {
  [MotionOutcome.QUEUED]: "QUEUED", [MotionOutcome.RUNNING]: "RUNNING",
  [MotionOutcome.SUCCEEDED]: "SUCCEEDED", [MotionOutcome.STOPPED]: "STOPPED",
  [MotionOutcome.PREEMPTED]: "PREEMPTED", [MotionOutcome.ABORTED]: "ABORTED",
  [MotionOutcome.REJECTED]: "REJECTED",
};
const phaseNames: Record<number, string> = {
  [MotionPhase.QUEUED]: "queued", [MotionPhase.MOVING]: "moving", [MotionPhase.HELD]: "held (0 % override)",
  [MotionPhase.STOPPING]: "stopping", [MotionPhase.ENDED]: "ended",
};

export const outcomeName = (o: MotionOutcome) => outcomeNames[o] ?? "UNSPECIFIED";

function parseWaypoints(text: string): { xMm: number; yMm: number }[] {
  const pts = text.split(/[;\n]/).map((s) => s.trim()).filter((s) => s !== "").map((s) => {
    const [x, y, extra] = s.split(/[,\s]+/).map(Number);
    if (x === undefined || y === undefined || extra !== undefined || !Number.isFinite(x) || !Number.isFinite(y)) {
      throw new Error(`waypoint "${s}": give "x, y" in mm`);
    }
    return { xMm: x, yMm: y };
  });
  if (pts.length === 0) throw new Error("give at least one waypoint");
  return pts;
}

function summary(p: Planned, r: PlanMotionResponse): HTMLElement {
  const d = seconds(r.duration);
  const pj = r.peakJointVelocity;
  const unit = p.spec.kind === "joints" ? "rad" : "mm";
  const box = el("div", { id: "plan-summary", attrs: { "data-duration-s": String(d) } },
    el("table", { cls: "status" },
      ...([
        ["Move", p.label],
        ["Duration", `${d.toFixed(3)} s`],
        ["Length", `${fmt(r.length, 3)} ${unit}`],
        ["Peak tool speed", `${fmt(r.peakToolSpeedMmPerS, 1)} mm/s`],
        ["Peak tool acceleration", `${fmt(r.peakToolAccelerationMmPerS2, 0)} mm/s²`],
        ["Peak joint rates", pj ? `${fmt(pj.theta1RadPerS, 3)}, ${fmt(pj.theta4RadPerS, 3)} rad/s` : "-"],
        ["Smallest margins", `Type 1 ${fmt(r.minType1MarginRad, 3)} rad, Type 2 ${fmt(r.minType2MarginRad, 3)} rad`],
        ["Binding limits", r.bindingLimits.join(", ") || "-"],
      ] as [string, string][]).map(([k, v]) => el("tr", {}, el("th", { text: k }), el("td", { text: v })))));
  return box;
}

function progressText(m: MotionStatus): string {
  const pr = m.progress;
  const phase = pr ? phaseNames[pr.phase] ?? "" : "";
  const done = pr ? `${(pr.fraction * 100).toFixed(1)} %` : "";
  const left = pr?.timeRemaining ? `${(durationMs(pr.timeRemaining) / 1000).toFixed(2)} s left` : "";
  const end = pr?.phase === MotionPhase.ENDED ? ` — ${outcomeName(m.outcome)}: ${m.endReason}` : "";
  return `motion ${m.motionId} (${m.kind}): ${phase} ${done} ${left}${end}`;
}

async function follow(bar: HTMLProgressElement, text: HTMLElement): Promise<void> {
  if (polling) return;
  polling = true;
  try {
    while (watched !== 0n) {
      const id = watched;
      let m: MotionStatus | undefined;
      try {
        m = (await motion.getMotion({ motionId: id })).motion;
      } catch {
        m = undefined;  // a failed poll is retried; the stream shows the connection
      }
      if (m) {
        bar.value = m.progress?.fraction ?? 0;
        text.textContent = progressText(m);
        text.dataset["outcome"] = outcomeName(m.outcome);
        text.dataset["motionId"] = m.motionId.toString();
        if (m.progress?.phase === MotionPhase.ENDED && watched === id) watched = 0n;
      }
      await new Promise((r) => setTimeout(r, 100));
    }
  } finally {
    polling = false;
  }
}

export function buildMoves(root: HTMLElement): void {
  const kindSelect = el("select", { id: "move-kind" }, ...kinds.map(([k, t]) => el("option", { value: k, text: t })));
  const tx = numberField("x (mm)", "move-x", 20), ty = numberField("y (mm)", "move-y", -155);
  const cx = numberField("centre x (mm)", "move-cx", 0), cy = numberField("centre y (mm)", "move-cy", -155);
  const sweep = numberField("sweep (rad, + CCW)", "move-sweep", Math.PI / 2);
  const turns = numberField("turns (- clockwise)", "move-turns", 1);
  const waypoints = el("textarea", { id: "move-waypoints", value: "20, -135\n-20, -135\n-20, -175\n20, -175", attrs: { rows: "4" } });
  const blend = numberField("blend (mm)", "move-blend", 5);
  const t1 = numberField("θ1 (rad)", "move-t1", -0.3576), t4 = numberField("θ4 (rad)", "move-t4", 0.3576);
  const pointSelect = el("select", { id: "move-point" });
  const speedLimit = numberField("tool speed limit (mm/s, empty: configured)", "move-speed", NaN);
  speedLimit.input.value = "";

  const groups: Record<Kind, HTMLElement> = {
    linear: el("div", {}, tx.row, ty.row),
    arc: el("div", {}, cx.row, cy.row, sweep.row),
    circle: el("div", {}, el("p", { cls: "hint", text: "From where the tool is, about the centre." })),
    path: el("div", {}, el("label", { cls: "field" }, el("span", { text: "waypoints (x, y per line, mm)" }), waypoints), blend.row),
    joints: el("div", {}, t1.row, t4.row),
    "point-linear": el("div", {}),
    "point-joints": el("div", {}),
  };
  // The circle shares the centre fields with the arc.
  const circleCentre = el("div", {});
  groups.circle.append(circleCentre, turns.row);
  const pointRow = el("label", { cls: "field" }, el("span", { text: "taught point" }), pointSelect);

  const showKind = () => {
    const k = kindSelect.value as Kind;
    for (const [name, g] of Object.entries(groups)) g.hidden = name !== k;
    if (k === "circle") circleCentre.append(cx.row, cy.row);
    if (k === "arc") groups.arc.prepend(cx.row, cy.row);
    if (k === "point-linear" || k === "point-joints") groups[k].append(pointRow);
  };
  kindSelect.addEventListener("change", showKind);

  const planned = (): Planned => {
    const k = kindSelect.value as Kind;
    const limits = speedLimit.input.value === "" ? {} : { toolSpeedMmPerS: readNumber(speedLimit.input) };
    let spec: MoveSpec, label: string;
    switch (k) {
      case "linear":
        spec = { kind: "linear", move: { target: { xMm: readNumber(tx.input), yMm: readNumber(ty.input) } } };
        label = `line to (${tx.input.value}, ${ty.input.value}) mm`;
        break;
      case "arc":
        spec = { kind: "arc", move: { center: { xMm: readNumber(cx.input), yMm: readNumber(cy.input) }, sweepRad: readNumber(sweep.input) } };
        label = `arc about (${cx.input.value}, ${cy.input.value}) mm, sweep ${sweep.input.value} rad`;
        break;
      case "circle":
        spec = { kind: "arc", move: { center: { xMm: readNumber(cx.input), yMm: readNumber(cy.input) }, turns: readNumber(turns.input) } };
        label = `${turns.input.value} turn(s) about (${cx.input.value}, ${cy.input.value}) mm`;
        break;
      case "path":
        spec = { kind: "path", move: { waypoints: parseWaypoints(waypoints.value), blendMm: readNumber(blend.input) } };
        label = `path through ${parseWaypoints(waypoints.value).length} points, blend ${blend.input.value} mm`;
        break;
      case "joints":
        spec = { kind: "joints", move: { target: { theta1Rad: readNumber(t1.input), theta4Rad: readNumber(t4.input) } } };
        label = `joints to (${t1.input.value}, ${t4.input.value}) rad`;
        break;
      case "point-linear":
      case "point-joints": {
        const name = pointSelect.value;
        if (!name) throw new Error("teach a point first");
        spec = k === "point-linear" ? { kind: "linear", move: { taughtPoint: name } } : { kind: "joints", move: { taughtPoint: name } };
        label = `${k === "point-linear" ? "line" : "joint move"} to ${name}`;
        break;
      }
    }
    return { spec, limits, label };
  };

  const planBox = el("div", { id: "plan-box" });
  const invalidate = () => {
    if (!previewed) return;
    previewed = null;
    store.preview = null;
    clear(planBox);
    refreshGates();
  };
  root.addEventListener("input", (ev) => { if (ev.target !== root) invalidate(); });
  kindSelect.addEventListener("change", invalidate);

  const M = MotionService.method;
  const preview = gate(el("button", { id: "btn-preview", text: "Preview", type: "button",
    title: "Plan the move (PlanMotion: nothing moves) and draw it on the map" }), { method: M.planMotion });
  preview.addEventListener("click", () => void attempt("PlanMotion", async () => {
    let p: Planned;
    try { p = planned(); } catch (e) { clear(planBox); planBox.append(el("p", { cls: "bad", text: String(e) })); throw e; }
    const r = await motion.planMotion(planRequest(p));
    previewed = p;
    store.preview = { path: r.samples.flatMap((s) => s.tool?.position ? [s.tool.position] : []), label: p.label };
    store.emit("preview");
    clear(planBox);
    planBox.append(summary(p, r));
    refreshGates();
  }));
  const exec = gate(el("button", { id: "btn-execute", text: "Execute", type: "button",
    title: "Run the previewed move" }), {
    method: M.moveLinear, lease: true,
    when: () => !previewed ? "preview the move first" : store.state && !store.state.enabled ? "enable the drives first" : null,
  });
  const bar = el("progress", { id: "move-bar", attrs: { max: "1", value: "0" } });
  const progress = el("div", { id: "move-progress", text: "no motion yet" });
  exec.addEventListener("click", () => void attempt("Execute", async () => {
    if (!previewed) return;
    const id = await execute(previewed, lease.leaseId());
    info(`motion ${id} started: ${previewed.label}`);
    watched = id;
    void follow(bar, progress);
  }));
  const cancel = gate(el("button", { id: "btn-cancel", text: "Cancel motion", type: "button",
    title: "Stop this motion only (controlled hold on its path)" }), {
    method: M.cancelMotion,
    when: () => store.state?.activeMotionId ? null : "no motion running",
  });
  cancel.addEventListener("click", () => void attempt("CancelMotion", async () => {
    const id = store.state?.activeMotionId ?? 0n;
    const r = await motion.cancelMotion({ motionId: id });
    info(r.cancelled ? `motion ${id} cancelled` : `motion ${id} had already ended`);
  }));
  // Follow any motion that runs, also one another client started.
  store.on("state", () => {
    const id = store.state?.activeMotionId ?? 0n;
    if (id !== 0n && id !== watched) {
      watched = id;
      void follow(bar, progress);
    }
  });

  const fillPoints = () => {
    const current = pointSelect.value;
    clear(pointSelect);
    for (const p of store.points) pointSelect.append(el("option", { value: p.pointId, text: p.pointId }));
    if (store.points.some((p) => p.pointId === current)) pointSelect.value = current;
  };
  store.on("points", fillPoints);
  setMoveTo((p: TaughtPoint, how) => {
    kindSelect.value = how === "linear" ? "point-linear" : "point-joints";
    showKind();
    fillPoints();
    pointSelect.value = p.pointId;
    invalidate();
    preview.click();
  });

  root.append(
    el("h3", { text: "Move" }),
    el("label", { cls: "field" }, el("span", { text: "kind" }), kindSelect),
    ...Object.values(groups), speedLimit.row,
    el("div", { cls: "row" }, preview, exec, cancel),
    planBox,
    el("div", { cls: "progress" }, bar, progress),
  );
  showKind();
}
