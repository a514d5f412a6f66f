// The live view: the workspace (with and without the singularity margins),
// the robot to scale, a fading trail of the tool, the plan preview and the
// taught points, drawn on requestAnimationFrame (the display's rate,
// >= 30 Hz) from the latest streamed state.
import { timestampMs } from "@bufbuild/protobuf/wkt";
import type { RobotState } from "@d2delta/client";
import { bounds, linkage, toP, type P } from "./geometry.js";
import { metrics } from "./metrics.js";
import { onState } from "./state_stream.js";
import { store } from "./store.js";

const TRAIL_MS = 3000;
const MAX_LATENCIES = 20000;

interface View { s: number; ox: number; oy: number }

const trail: { p: P; t: number }[] = [];
let lastDrawn: RobotState | undefined;

let palette: Record<string, string> | undefined;

function colors(): Record<string, string> {
  return (palette ??= readPalette());
}

function readPalette(): Record<string, string> {
  // The stylesheet's custom properties: the palette stays in app.css.
  const cs = getComputedStyle(document.documentElement);
  const v = (n: string, d: string) => cs.getPropertyValue(n).trim() || d;
  return {
    bg: v("--canvas-bg", "#fff"), ws: v("--ws-fill", "#e6f0fa"), wsLine: v("--ws-line", "#6a8caf"),
    raw: v("--ws-raw", "#c0392b"), base: v("--base", "#333"), arm: v("--arm", "#1f5f9e"),
    distal: v("--distal", "#3c8dbc"), bar: v("--bar", "#e67e22"), tool: v("--tool", "#c0392b"),
    trail: v("--trail", "192, 57, 43"), plan: v("--plan", "#27ae60"), point: v("--point", "#8e44ad"),
    text: v("--text", "#222"),
  };
}

function view(canvas: HTMLCanvasElement): View | null {
  const info = store.info?.geometry;
  if (!info) return null;
  const reach = Math.max(info.l1Mm ?? 0, info.l4Mm ?? 0);
  const half = (info.l5Mm ?? 0) / 2;
  // Until the workspace has come: the arms' full reach below the base.
  const below = store.workspace?.rawOuter.map(toP) ??
    [{ x: 0, y: -reach - Math.max(info.l2Mm ?? 0, info.l3Mm ?? 0) }];
  // The arms rise above the base (theta1 up to +pi/4): keep them in view.
  const b = bounds([...below, { x: -half - reach, y: reach }, { x: half + reach, y: reach }]);
  const margin = 12;
  const w = canvas.width, h = canvas.height;
  const s = Math.min((w - 2 * margin) / (b.x1 - b.x0), (h - 2 * margin) / (b.y1 - b.y0));
  // Screen y grows downward; the robot's +y is up: flip, so that the robot
  // hangs the right way up from its base.
  return { s, ox: margin + (w - 2 * margin - s * (b.x1 - b.x0)) / 2 - s * b.x0,
           oy: margin + (h - 2 * margin - s * (b.y1 - b.y0)) / 2 + s * b.y1 };
}

const sx = (v: View, p: P) => v.ox + v.s * p.x;
const sy = (v: View, p: P) => v.oy - v.s * p.y;

function poly(ctx: CanvasRenderingContext2D, v: View, pts: readonly P[], close: boolean): void {
  ctx.beginPath();
  pts.forEach((p, i) => (i === 0 ? ctx.moveTo(sx(v, p), sy(v, p)) : ctx.lineTo(sx(v, p), sy(v, p))));
  if (close) ctx.closePath();
}

function line(ctx: CanvasRenderingContext2D, v: View, a: P, b: P, width: number, color: string): void {
  ctx.strokeStyle = color;
  ctx.lineWidth = width;
  ctx.beginPath();
  ctx.moveTo(sx(v, a), sy(v, a));
  ctx.lineTo(sx(v, b), sy(v, b));
  ctx.stroke();
}

function dot(ctx: CanvasRenderingContext2D, v: View, p: P, r: number, color: string): void {
  ctx.fillStyle = color;
  ctx.beginPath();
  ctx.arc(sx(v, p), sy(v, p), r, 0, 2 * Math.PI);
  ctx.fill();
}

function draw(canvas: HTMLCanvasElement, ctx: CanvasRenderingContext2D): void {
  const c = colors();
  ctx.fillStyle = c.bg;
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const v = view(canvas);
  if (!v) return;
  const dpr = window.devicePixelRatio || 1;
  // Workspace: the margins' region filled, the arms' reach dashed.
  const ws = store.workspace ?? { outer: [], holes: [], rawOuter: [] };
  ctx.fillStyle = c.ws;
  poly(ctx, v, ws.outer.map(toP), true);
  ctx.fill();
  for (const hole of ws.holes) { ctx.fillStyle = c.bg; poly(ctx, v, hole.map(toP), true); ctx.fill(); }
  ctx.strokeStyle = c.wsLine; ctx.lineWidth = dpr;
  poly(ctx, v, ws.outer.map(toP), true); ctx.stroke();
  ctx.setLineDash([4 * dpr, 4 * dpr]); ctx.strokeStyle = c.raw;
  poly(ctx, v, ws.rawOuter.map(toP), true); ctx.stroke();
  ctx.setLineDash([]);

  // Taught points.
  ctx.font = `${11 * dpr}px sans-serif`;
  for (const tp of store.points) {
    if (!tp.tool) continue;
    const p = toP(tp.tool);
    dot(ctx, v, p, 3 * dpr, c.point);
    ctx.fillStyle = c.point;
    ctx.fillText(tp.pointId, sx(v, p) + 5 * dpr, sy(v, p) - 4 * dpr);
  }

  // The plan preview.
  const pv = store.preview;
  if (pv && pv.path.length > 1) {
    ctx.setLineDash([6 * dpr, 3 * dpr]);
    ctx.strokeStyle = c.plan; ctx.lineWidth = 2 * dpr;
    poly(ctx, v, pv.path.map(toP), false); ctx.stroke();
    ctx.setLineDash([]);
    dot(ctx, v, toP(pv.path[pv.path.length - 1]!), 4 * dpr, c.plan);
  }

  // The trail, fading with age.
  const now = performance.now();
  while (trail.length && now - trail[0]!.t > TRAIL_MS) trail.shift();
  ctx.lineWidth = 2 * dpr;
  for (let i = 1; i < trail.length; i++) {
    const age = (now - trail[i]!.t) / TRAIL_MS;
    ctx.strokeStyle = `rgba(${c.trail}, ${(1 - age).toFixed(3)})`;
    ctx.beginPath();
    ctx.moveTo(sx(v, trail[i - 1]!.p), sy(v, trail[i - 1]!.p));
    ctx.lineTo(sx(v, trail[i]!.p), sy(v, trail[i]!.p));
    ctx.stroke();
  }

  // The robot.
  const st = store.state;
  const g = store.info!.geometry!;
  if (st?.measuredJoints && st.tool) {
    const k = linkage(g, st.measuredJoints, st.tool);
    line(ctx, v, k.a, k.b, 6 * dpr, c.base);
    line(ctx, v, k.a, k.f, 5 * dpr, c.arm);
    line(ctx, v, k.b, k.c, 5 * dpr, c.arm);
    line(ctx, v, k.f, k.e, 3 * dpr, c.distal);
    line(ctx, v, k.c, k.d, 3 * dpr, c.distal);
    line(ctx, v, k.e, k.d, 4 * dpr, c.bar);
    for (const p of [k.a, k.b]) dot(ctx, v, p, 5 * dpr, c.base);
    for (const p of [k.f, k.c, k.e, k.d]) dot(ctx, v, p, 3 * dpr, c.distal);
    dot(ctx, v, k.o, 3.5 * dpr, c.tool);
    if (st.tcp && st.tcpFrame === "") {
      // The TCP (o plus the tool offset): a cross.
      const t = toP(st.tcp), r = 5 * dpr;
      ctx.strokeStyle = c.tool; ctx.lineWidth = 1.5 * dpr;
      ctx.beginPath();
      ctx.moveTo(sx(v, t) - r, sy(v, t)); ctx.lineTo(sx(v, t) + r, sy(v, t));
      ctx.moveTo(sx(v, t), sy(v, t) - r); ctx.lineTo(sx(v, t), sy(v, t) + r);
      ctx.stroke();
    }
  }

  // Scale bar (50 mm) and the frame's axes at the origin.
  const bar = 50 * v.s;
  ctx.strokeStyle = c.text; ctx.fillStyle = c.text; ctx.lineWidth = 2 * dpr;
  ctx.beginPath(); ctx.moveTo(12 * dpr, canvas.height - 12 * dpr);
  ctx.lineTo(12 * dpr + bar, canvas.height - 12 * dpr); ctx.stroke();
  ctx.fillText("50 mm", 12 * dpr, canvas.height - 16 * dpr);
  const o = { x: 0, y: 0 };
  line(ctx, v, o, { x: 20, y: 0 }, dpr, c.text);
  line(ctx, v, o, { x: 0, y: 20 }, dpr, c.text);
  ctx.fillText("x", sx(v, { x: 22, y: 0 }), sy(v, { x: 22, y: 0 }) + 4 * dpr);
  ctx.fillText("y", sx(v, { x: 0, y: 24 }) - 3 * dpr, sy(v, { x: 0, y: 24 }));

  metrics.framesDrawn++;
  if (st && st !== lastDrawn) {
    lastDrawn = st;
    metrics.statesDrawn++;
    if (metrics.firstFrameMs === null) metrics.firstFrameMs = performance.now();
    if (st.time && metrics.latenciesMs.length < MAX_LATENCIES) {
      metrics.latenciesMs.push(Date.now() - timestampMs(st.time));
    }
  }
}

export function startLiveView(canvas: HTMLCanvasElement): void {
  const ctx = canvas.getContext("2d");
  if (!ctx) throw new Error("no 2D canvas");
  const resize = () => {
    const dpr = window.devicePixelRatio || 1;
    const r = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(r.width * dpr));
    canvas.height = Math.max(1, Math.round(r.height * dpr));
  };
  new ResizeObserver(resize).observe(canvas);
  resize();
  onState((st) => {
    if (st.tool) trail.push({ p: toP(st.tool), t: performance.now() });
  });
  const frame = () => {
    draw(canvas, ctx);
    requestAnimationFrame(frame);
  };
  requestAnimationFrame(frame);
}
