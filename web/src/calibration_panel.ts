// Calibration: the server's fitting jobs with their progress, a job's
// report (parameters with uncertainty, residuals, identifiability, the
// verdict), and putting a result into service or rolling back (admins,
// with the lease). Progress by polling (ListCalibrationJobs, GetCalibrationJob)
// while this page is open, never by a second stream: the tab's one
// long-lived call is the state's, and a browser has 6 connections per host
// for all its tabs.
import { timestampDate } from "@bufbuild/protobuf/wkt";
import {
  CalibrationJobView, CalibrationJob_State, CalibrationResult_Verdict, CalibrationService,
  type CalibrationJob, type CalibrationResult, type ResidualSummary,
} from "@d2delta/client";
import { calibration } from "./api.js";
import { gate, refreshGates } from "./gates.js";
import * as lease from "./lease.js";
import { attempt, info } from "./messages.js";
import { clear, el, fmt } from "./ui.js";

const S = CalibrationService.method;

const stateNames: Record<number, string> = {
  [CalibrationJob_State.QUEUED]: "QUEUED", [CalibrationJob_State.RUNNING]: "RUNNING",
  [CalibrationJob_State.SUCCEEDED]: "SUCCEEDED", [CalibrationJob_State.FAILED]: "FAILED",
  [CalibrationJob_State.CANCELLED]: "CANCELLED",
};
const verdictNames: Record<number, string> = {
  [CalibrationResult_Verdict.OK]: "OK", [CalibrationResult_Verdict.NOT_CONVERGED]: "NOT_CONVERGED",
  [CalibrationResult_Verdict.NOT_IDENTIFIABLE]: "NOT_IDENTIFIABLE",
  [CalibrationResult_Verdict.INVALID_GEOMETRY]: "INVALID_GEOMETRY",
  [CalibrationResult_Verdict.LOW_REDUNDANCY]: "LOW_REDUNDANCY",
};

const running = (j: CalibrationJob) =>
  j.state === CalibrationJob_State.QUEUED || j.state === CalibrationJob_State.RUNNING;

function progress(j: CalibrationJob): string {
  const p = j.progress;
  if (!p || !running(j)) return j.result ? `verdict ${verdictNames[j.result.verdict] ?? "?"}` : j.error?.message ?? "";
  const stage = ["", "fit", "uncertainty", "holdout"][p.stage] ?? "";
  return `${stage}${p.folds ? ` fold ${p.fold}/${p.folds}` : ""}, iteration ${p.iteration}, ` +
    `cost ${p.cost.toExponential(3)}, ${(p.fractionDone * 100).toFixed(0)} %`;
}

function residualRow(name: string, r: ResidualSummary | undefined): HTMLTableRowElement {
  return el("tr", {}, el("th", { text: name }),
    el("td", { text: r ? String(r.count) : "-" }), el("td", { text: r ? fmt(r.rmsMm, 4) : "-" }),
    el("td", { text: r ? fmt(r.maxMm, 4) : "-" }), el("td", { text: r ? fmt(r.normalisedRms, 3) : "-" }));
}

function report(res: CalibrationResult): HTMLElement {
  const params = el("table", { cls: "list" },
    el("thead", {}, el("tr", {}, ...["Parameter", "Free", "Start", "Fitted", "± (1σ)", "Prior"].map((h) => el("th", { text: h })))),
    el("tbody", {}, ...res.parameters.map((p) => el("tr", {},
      el("td", { text: p.name }), el("td", { text: p.free ? "yes" : "fixed" }),
      el("td", { text: fmt(p.startValue, 5) }), el("td", { text: fmt(p.value, 5) }),
      el("td", { text: p.stdDev === undefined ? "-" : p.stdDev.toExponential(2) }),
      el("td", { text: p.prior ? `${fmt(p.prior.value, 4)} ± ${fmt(p.prior.sigma, 4)}${p.priorIgnored ? " (ignored)" : ""}` : "" })))));
  const residuals = el("table", { cls: "list" },
    el("thead", {}, el("tr", {}, ...["Residuals", "Samples", "RMS (mm)", "Max (mm)", "Normalised RMS"].map((h) => el("th", { text: h })))),
    el("tbody", {}, residualRow("before", res.before), residualRow("after", res.after),
      residualRow("after, inliers", res.afterInliers), residualRow("holdout", res.holdout)));
  const id = res.identifiability;
  const ident = el("ul", {},
    el("li", { text: `identifiable: ${id ? (id.identifiable ? "yes" : "no") : "-"}; rank ${id?.rank ?? "-"} of ${id?.columns.length ?? "-"}; condition number ${fmt(res.conditionNumber, 1)}` }),
    el("li", { text: `not identifiable: ${res.notIdentifiable.join("; ") || "none"}` }),
    el("li", { text: `weakly identifiable: ${res.weaklyIdentifiable.join("; ") || "none"}` }),
    el("li", { text: `degrees of freedom ${res.degreesOfFreedom}, reduced chi-square ${fmt(res.reducedChiSquare, 3)}; ${res.converged ? "converged" : "not converged"} in ${res.iterations} iterations (${res.solverMessage})` }),
    el("li", { text: `outliers: ${res.outliers.length ? res.outliers.join(", ") : "none"}` }));
  const box = el("div", { id: "calibration-report" },
    el("p", { cls: res.verdict === CalibrationResult_Verdict.OK ? "good" : "bad",
      attrs: { "data-verdict": verdictNames[res.verdict] ?? "UNSPECIFIED" },
      text: `Verdict: ${verdictNames[res.verdict] ?? "UNSPECIFIED"}${res.calibratedValid ? "" : ` (geometry invalid: ${res.calibratedError})`}` }),
    params, residuals, el("h4", { text: "Identifiability" }), ident,
    ...res.notes.map((n) => el("p", { cls: "hint", text: n })));
  if (res.reportText) box.append(el("details", {}, el("summary", { text: "Full report" }), el("pre", { text: res.reportText })));
  return box;
}

export function buildCalibration(root: HTMLElement, isOpen: () => boolean): { refresh: () => Promise<void> } {
  const jobsBody = el("tbody", { id: "jobs-body" });
  const versionsBody = el("tbody", { id: "versions-body" });
  const detail = el("div", { id: "job-detail" });
  let selected = "";
  let selectedJob: CalibrationJob | undefined;

  const apply = gate(el("button", { id: "btn-apply", text: "Apply this result", type: "button",
    title: "Put the fitted geometry into service (a new version; self-tested)" }), {
    method: S.applyCalibration, lease: true,
    when: () => !selectedJob ? "select a job" :
      selectedJob.result?.verdict !== CalibrationResult_Verdict.OK ? "only a job whose verdict is OK can be applied" : null,
  });
  apply.addEventListener("click", () => void attempt("ApplyCalibration", async () => {
    const r = await calibration.applyCalibration({ leaseId: lease.leaseId(), job: selected, requestId: crypto.randomUUID() });
    info(`calibration version ${r.applied?.version} applied`);
    await refresh();
  }));

  const showJob = async (name: string) => {
    selected = name;
    await attempt("GetCalibrationJob", async () => {
      const r = await calibration.getCalibrationJob({ name, view: CalibrationJobView.FULL });
      selectedJob = r.job;
      clear(detail);
      const j = r.job;
      if (!j) return;
      detail.append(el("h4", { text: `${j.name}${j.label ? ` — ${j.label}` : ""}: ${stateNames[j.state] ?? "?"}` }),
        el("p", { id: "job-progress", text: progress(j) }));
      if (j.error) detail.append(el("p", { cls: "bad", text: `error: ${j.error.message}` }));
      if (j.result) detail.append(report(j.result), apply);
      refreshGates();
    });
  };

  const refresh = async () => {
    await attempt("ListCalibrationJobs", async () => {
      const r = await calibration.listCalibrationJobs({});
      clear(jobsBody);
      for (const j of r.jobs) {
        jobsBody.append(el("tr", { attrs: { "data-job": j.name } },
          el("td", {}, el("button", { text: j.name, type: "button", cls: "small", on: { click: () => void showJob(j.name) } })),
          el("td", { text: stateNames[j.state] ?? "?" }), el("td", { text: j.label }),
          el("td", { text: String(j.sampleCount) }), el("td", { text: progress(j) })));
        if (j.name === selected && (running(j) || !selectedJob || running(selectedJob))) void showJob(j.name);
      }
      if (r.jobs.length === 0) jobsBody.append(el("tr", {}, el("td", { text: "no jobs", attrs: { colspan: "5" } })));
    });
    await attempt("ListCalibrations", async () => {
      const r = await calibration.listCalibrations({});
      clear(versionsBody);
      for (const v of r.versions) {
        const rb = gate(el("button", { text: "Roll back to this", type: "button", cls: "small" }), {
          method: S.rollbackCalibration, lease: true, when: () => v.current ? "in use" : null,
        }, true);
        rb.addEventListener("click", () => void attempt("RollbackCalibration", async () => {
          const a = await calibration.rollbackCalibration({ leaseId: lease.leaseId(), version: v.version, requestId: crypto.randomUUID() });
          info(`rolled back to version ${v.version} (now version ${a.applied?.version})`);
          await refresh();
        }));
        const g = v.geometry;
        versionsBody.append(el("tr", {},
          el("td", { text: `${v.version}${v.current ? " (current)" : ""}` }), el("td", { text: v.source }),
          el("td", { text: v.applyTime && v.applyTime.seconds !== 0n ? timestampDate(v.applyTime).toLocaleString() : "-" }),
          el("td", { text: g ? `L1 ${fmt(g.l1Mm, 3)}, L2 ${fmt(g.l2Mm, 3)}, L3 ${fmt(g.l3Mm, 3)}, L4 ${fmt(g.l4Mm, 3)}, L5 ${fmt(g.l5Mm, 3)}, L6 ${fmt(g.l6Mm, 3)}` : "" }),
          el("td", {}, rb)));
      }
    });
  };

  const file = el("input", { id: "samples-file", type: "file", attrs: { accept: ".csv,text/csv" } });
  const label = el("input", { id: "job-label", attrs: { placeholder: "label" } });
  const create = gate(el("button", { id: "btn-create-job", text: "Fit these samples", type: "button",
    title: "A samples CSV as d2calib reads it (theta1_rad, theta4_rad, x_mm, y_mm[, sigma_mm])" }), {
    method: S.createCalibrationJob,
  });
  create.addEventListener("click", () => void attempt("CreateCalibrationJob", async () => {
    const f = file.files?.[0];
    if (!f) throw new Error("choose a samples CSV file first");
    const r = await calibration.createCalibrationJob({ samplesCsv: await f.text(), label: label.value, requestId: crypto.randomUUID() });
    info(`${r.job?.name} queued (${r.job?.sampleCount} samples)`);
    if (r.job) selected = r.job.name;
    await refresh();
  }));

  // While the page is open: 1 s polls while a job runs, else every 5 s.
  let busy = false;
  const tick = async () => {
    if (isOpen() && !busy) {
      busy = true;
      try { await refresh(); } finally { busy = false; }
    }
    const active = Array.from(jobsBody.querySelectorAll("tr")).some((tr) =>
      /QUEUED|RUNNING/.test(tr.textContent ?? ""));
    setTimeout(() => void tick(), active ? 1000 : 5000);
  };
  setTimeout(() => void tick(), 1000);

  root.append(
    el("h3", { text: "Calibration jobs" }),
    el("div", { cls: "row" }, file, label, create,
      el("button", { text: "Refresh", type: "button", on: { click: () => void refresh() } })),
    el("table", { cls: "list" }, el("thead", {}, el("tr", {},
      ...["Job", "State", "Label", "Samples", "Progress / verdict"].map((h) => el("th", { text: h })))), jobsBody),
    detail,
    el("h3", { text: "Geometry versions" }),
    el("table", { cls: "list" }, el("thead", {}, el("tr", {},
      ...["Version", "Source", "Applied", "Geometry (mm)", ""].map((h) => el("th", { text: h })))), versionsBody));
  return { refresh };
}
