// Taught points (CellService): teach the current pose, rename, delete, and
// "move to" (which fills the move form, so that the move is previewed
// before it runs).
import { CellService, type TaughtPoint } from "@d2delta/client";
import { cell } from "./api.js";
import { gate } from "./gates.js";
import { attempt, info } from "./messages.js";
import { store } from "./store.js";
import { clear, el, fmt } from "./ui.js";

const C = CellService.method;
let onMoveTo: (p: TaughtPoint, how: "linear" | "joints") => void = () => {};

export function setMoveTo(f: typeof onMoveTo): void {
  onMoveTo = f;
}

export async function refreshPoints(): Promise<void> {
  await attempt("ListTaughtPoints", async () => {
    const r = await cell.listTaughtPoints({});
    store.points = r.points;
    store.emit("points");
  });
}

function row(p: TaughtPoint): HTMLTableRowElement {
  const line = el("button", { text: "Line to", type: "button", cls: "small",
    on: { click: () => onMoveTo(p, "linear") } });
  const joints = el("button", { text: "Joints to", type: "button", cls: "small",
    on: { click: () => onMoveTo(p, "joints") } });
  const nameInput = el("input", { value: p.pointId, cls: "rename", attrs: { "aria-label": "new name" } });
  const rename = gate(el("button", { text: "Rename", type: "button", cls: "small" }), { method: C.renameTaughtPoint }, true);
  rename.addEventListener("click", () => void attempt("RenameTaughtPoint", async () => {
    await cell.renameTaughtPoint({ pointId: p.pointId, newPointId: nameInput.value.trim(), requestId: crypto.randomUUID() });
    info(`renamed ${p.pointId} to ${nameInput.value.trim()}`);
    await refreshPoints();
  }));
  const del = gate(el("button", { text: "Delete", type: "button", cls: "small" }), { method: C.deleteTaughtPoint }, true);
  del.addEventListener("click", () => void attempt("DeleteTaughtPoint", async () => {
    await cell.deleteTaughtPoint({ pointId: p.pointId, requestId: crypto.randomUUID() });
    info(`deleted ${p.pointId}`);
    await refreshPoints();
  }));
  const t = p.tool, j = p.joints;
  return el("tr", { attrs: { "data-point": p.pointId } },
    el("td", {}, nameInput),
    el("td", { text: t ? `${fmt(t.xMm)}, ${fmt(t.yMm)}` : "-" }),
    el("td", { text: j ? `${fmt(j.theta1Rad, 4)}, ${fmt(j.theta4Rad, 4)}` : "-" }),
    el("td", {}, line, joints, rename, del));
}

export function buildPoints(root: HTMLElement): void {
  const name = el("input", { id: "teach-name", attrs: { placeholder: "name (a-z, 0-9, -, _)" } });
  const teach = gate(el("button", { id: "btn-teach", text: "Teach current pose", type: "button" }), {
    method: C.createTaughtPoint,
  });
  teach.addEventListener("click", () => void attempt("CreateTaughtPoint", async () => {
    // No pose given: the server stores the measured pose of this moment.
    const r = await cell.createTaughtPoint({ pointId: name.value.trim(), requestId: crypto.randomUUID() });
    info(`taught ${r.point?.pointId}`);
    name.value = "";
    await refreshPoints();
  }));
  const body = el("tbody", { id: "points-body" });
  const table = el("table", { cls: "list" },
    el("thead", {}, el("tr", {}, el("th", { text: "Point" }), el("th", { text: "o (mm)" }),
      el("th", { text: "Joints (rad)" }), el("th", { text: "" }))), body);
  store.on("points", () => {
    clear(body);
    for (const p of store.points) body.append(row(p));
    if (store.points.length === 0) body.append(el("tr", {}, el("td", { text: "no taught points", attrs: { colspan: "4" } })));
  });
  root.append(el("h3", { text: "Taught points" }), el("div", { cls: "row" }, name, teach), table);
}
