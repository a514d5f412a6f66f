// Records: the motions the server remembers (ListMotions) and, for one,
// planned against measured position, velocity, acceleration and the
// following error over time (GetExecutionRecord; the paper's Figures 7-12
// for the circle), with the record as CSV (the columns and number format of
// the Python client's record_csv, so the files compare).
import { durationMs } from "@bufbuild/protobuf/wkt";
import type { GetExecutionRecordResponse, MotionStatus } from "@d2delta/client";
import { motion } from "./api.js";
import { attempt } from "./messages.js";
import { outcomeName } from "./moves.js";
import { clear, el, fmt } from "./ui.js";

export const RECORD_CSV_COLUMNS = [
  "time_s", "braking",
  "planned_x_mm", "planned_y_mm", "planned_vx_mm_per_s", "planned_vy_mm_per_s",
  "planned_ax_mm_per_s2", "planned_ay_mm_per_s2",
  "measured_x_mm", "measured_y_mm", "measured_vx_mm_per_s",
  "measured_vy_mm_per_s", "measured_ax_mm_per_s2", "measured_ay_mm_per_s2",
  "commanded_theta1_rad", "commanded_theta4_rad",
  "measured_theta1_rad", "measured_theta4_rad",
] as const;

export function recordCsv(rec: GetExecutionRecordResponse): string {
  const rows = [RECORD_CSV_COLUMNS.join(",")];
  for (const s of rec.samples) {
    const p = s.plannedTool, m = s.measuredTool;
    const v = [
      s.timeS, s.braking ? 1 : 0,
      p?.position?.xMm, p?.position?.yMm, p?.velocity?.vxMmPerS, p?.velocity?.vyMmPerS,
      p?.acceleration?.axMmPerS2, p?.acceleration?.ayMmPerS2,
      m?.position?.xMm, m?.position?.yMm, m?.velocity?.vxMmPerS, m?.velocity?.vyMmPerS,
      m?.acceleration?.axMmPerS2, m?.acceleration?.ayMmPerS2,
      s.commanded?.theta1Rad, s.commanded?.theta4Rad,
      s.measuredJoints?.position?.theta1Rad, s.measuredJoints?.position?.theta4Rad,
    ];
    rows.push(v.map((x) => String(x ?? 0)).join(","));
  }
  return rows.join("\r\n") + "\r\n";
}

const SERIES_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"];

// uPlot is loaded with the first plot (its own chunk): the live view's
// first frame need not wait for a chart library.
type UPlot = typeof import("uplot");
let uPlotModule: Promise<UPlot> | undefined;
const loadUPlot = () => (uPlotModule ??= import("uplot").then((m) => m.default));

function chart(uPlot: UPlot, root: HTMLElement, title: string, unit: string, t: number[],
               series: [string, number[]][], dashedPlanned = true): void {
  const box = el("div", { cls: "chart" });
  root.append(box);
  // Two charts a row.
  const width = Math.max(300, Math.min(680, root.clientWidth / 2 - 24));
  new uPlot({
    title, width, height: 200,
    scales: { x: { time: false } },
    axes: [{ label: "t (s)" }, { label: unit }],
    series: [{ label: "t" }, ...series.map(([label], i) => ({
      label, stroke: SERIES_COLORS[i % SERIES_COLORS.length]!, width: 1.5,
      ...(dashedPlanned && label.startsWith("planned") ? { dash: [6, 3] } : {}),
    }))],
  }, [t, ...series.map(([, d]) => d)], box);
}

async function plots(root: HTMLElement, rec: GetExecutionRecordResponse): Promise<void> {
  const uPlot = await loadUPlot();
  const grid = el("div", { cls: "charts" });
  root.append(grid);
  const s = rec.samples;
  const t = s.map((x) => x.timeS);
  const pick = (f: (x: (typeof s)[number]) => number | undefined) => s.map((x) => f(x) ?? NaN);
  const pair = (title: string, unit: string, planned: (x: (typeof s)[number]) => number | undefined,
                measured: (x: (typeof s)[number]) => number | undefined) =>
    chart(uPlot, grid, title, unit, t, [["planned", pick(planned)], ["measured", pick(measured)]]);
  // As the paper's Figures 7-12: X and Y of position, velocity and acceleration.
  pair("X position", "mm", (x) => x.plannedTool?.position?.xMm, (x) => x.measuredTool?.position?.xMm);
  pair("Y position", "mm", (x) => x.plannedTool?.position?.yMm, (x) => x.measuredTool?.position?.yMm);
  pair("X velocity", "mm/s", (x) => x.plannedTool?.velocity?.vxMmPerS, (x) => x.measuredTool?.velocity?.vxMmPerS);
  pair("Y velocity", "mm/s", (x) => x.plannedTool?.velocity?.vyMmPerS, (x) => x.measuredTool?.velocity?.vyMmPerS);
  pair("X acceleration", "mm/s²", (x) => x.plannedTool?.acceleration?.axMmPerS2, (x) => x.measuredTool?.acceleration?.axMmPerS2);
  pair("Y acceleration", "mm/s²", (x) => x.plannedTool?.acceleration?.ayMmPerS2, (x) => x.measuredTool?.acceleration?.ayMmPerS2);
  const err = s.map((x) => {
    const p = x.plannedTool?.position, m = x.measuredTool?.position;
    return p && m ? Math.hypot(p.xMm - m.xMm, p.yMm - m.yMm) : NaN;
  });
  chart(uPlot, grid, "Following error |planned - measured| of the tool", "mm", t, [["error", err]], false);
}

function motionRow(m: MotionStatus, open: (id: bigint) => void): HTMLTableRowElement {
  const d = m.plannedDuration ? durationMs(m.plannedDuration) / 1000 : 0;
  return el("tr", { attrs: { "data-motion": m.motionId.toString() } },
    el("td", {}, el("button", { text: String(m.motionId), type: "button", cls: "small", on: { click: () => open(m.motionId) } })),
    el("td", { text: m.kind }), el("td", { text: outcomeName(m.outcome) }), el("td", { text: m.endReason }),
    el("td", { text: `${d.toFixed(3)} s` }), el("td", { text: `${fmt(m.maxFollowingErrorRad * 1000, 3)} mrad` }));
}

export function buildRecords(root: HTMLElement): { refresh: () => Promise<void> } {
  const body = el("tbody", { id: "motions-body" });
  const detail = el("div", { id: "record-detail" });
  let csvUrl = "";

  const open = (id: bigint) => void attempt("GetExecutionRecord", async () => {
    const rec = await motion.getExecutionRecord({ motionId: id });
    clear(detail);
    if (csvUrl) URL.revokeObjectURL(csvUrl);
    csvUrl = URL.createObjectURL(new Blob([recordCsv(rec)], { type: "text/csv" }));
    const m = rec.motion;
    let maxErr = 0;
    for (const s of rec.samples) {
      const p = s.plannedTool?.position, q = s.measuredTool?.position;
      if (p && q) maxErr = Math.max(maxErr, Math.hypot(p.xMm - q.xMm, p.yMm - q.yMm));
    }
    detail.append(
      el("p", { id: "record-summary", attrs: { "data-motion": id.toString(), "data-samples": String(rec.samples.length) },
        text: `motion ${id} (${m?.kind ?? "?"}), ${m ? outcomeName(m.outcome) : ""}: ${m?.endReason ?? ""}; ` +
          `${rec.samples.length} samples every ${rec.samplePeriod ? durationMs(rec.samplePeriod) : 0} ms` +
          `${rec.truncated ? " (truncated)" : ""}; max tracking error ${maxErr.toFixed(4)} mm` }),
      el("a", { id: "csv-link", text: "Download CSV", attrs: { href: csvUrl, download: `motion-${id}.csv` } }));
    await plots(detail, rec);
  });

  const refresh = async () => {
    await attempt("ListMotions", async () => {
      const r = await motion.listMotions({ pageSize: 50 });
      clear(body);
      for (const m of r.motions) body.append(motionRow(m, open));
      if (r.motions.length === 0) body.append(el("tr", {}, el("td", { text: "no motions yet", attrs: { colspan: "6" } })));
    });
  };
  root.append(
    el("div", { cls: "row" }, el("h3", { text: "Recent motions" }),
      el("button", { id: "btn-motions-refresh", text: "Refresh", type: "button", on: { click: () => void refresh() } })),
    el("table", { cls: "list" }, el("thead", {}, el("tr", {},
      ...["Motion", "Kind", "Outcome", "End reason", "Planned", "Max following error"].map((h) => el("th", { text: h })))), body),
    detail);
  return { refresh };
}
