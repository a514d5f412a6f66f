// The controls that are always visible: the lease, power, faults, the three
// stops and the speed override.
import {
  ControllerState, MotionService, StopCategory,
} from "@d2delta/client";
import { motion } from "./api.js";
import { gate } from "./gates.js";
import * as lease from "./lease.js";
import { attempt, info } from "./messages.js";
import { store } from "./store.js";
import { el } from "./ui.js";

const M = MotionService.method;

function button(id: string, text: string, help: string, cls = ""): HTMLButtonElement {
  return el("button", { id, text, title: help, cls, type: "button" });
}

export function buildControls(root: HTMLElement): void {
  const acquire = gate(button("btn-acquire", "Acquire lease",
    "Take the motion lease (one holder at a time; renewed while this tab lives)"), {
    method: M.acquireLease,
    when: () => store.lease ? "this tab holds the lease" :
      store.state?.leaseHolder ? `held by ${store.state.leaseHolder}` : null,
  });
  acquire.addEventListener("click", () => void attempt("AcquireLease", lease.acquire));
  const release = gate(button("btn-release", "Release lease", "Give the lease up (a running motion stops)"), {
    method: M.releaseLease, lease: true,
  });
  release.addEventListener("click", () => void attempt("ReleaseLease", lease.release));

  const st = () => store.state?.controllerState;
  const enable = gate(button("btn-enable", "Enable", "Power the drives (bumpless), wait until IDLE"), {
    method: M.enable, lease: true,
    when: () => store.state?.enabled ? "already enabled" :
      st() === ControllerState.FAULT ? "in FAULT: Reset faults first" : null,
  });
  enable.addEventListener("click", () => void attempt("Enable", async () => {
    await motion.enable({ leaseId: lease.leaseId() });
    info("enabled");
  }));
  const disable = gate(button("btn-disable", "Disable", "Category 1 stop, then power off"), {
    method: M.disable,
    when: () => store.state && !store.state.enabled ? "already disabled" : null,
  });
  disable.addEventListener("click", () => void attempt("Disable", async () => {
    await motion.disable({});
    info("disabled");
  }));
  const reset = gate(button("btn-reset", "Reset faults", "FAULT -> DISABLED"), {
    method: M.resetFaults, lease: true,
    when: () => st() !== undefined && st() !== ControllerState.FAULT ? "no fault to reset" : null,
  });
  reset.addEventListener("click", () => void attempt("ResetFaults", async () => {
    await motion.resetFaults({ leaseId: lease.leaseId() });
    info("faults reset");
  }));

  // Stop needs no lease and every role may send it: never disabled.
  const stops: [StopCategory, string, string, string][] = [
    [StopCategory.CONTROLLED_HOLD, "btn-stop", "Stop",
      "Controlled stop on the path; power stays on (IEC 60204-1 category 2)"],
    [StopCategory.CONTROLLED_POWER_OFF, "btn-stop-off", "Stop + power off",
      "Controlled stop on the path, then power off (category 1)"],
    [StopCategory.IMMEDIATE_POWER_OFF, "btn-stop-now", "Power off now",
      "Power off at once (category 0): the drives coast or brake"],
  ];
  const stopRow = el("div", { cls: "row stops" });
  for (const [category, id, text, help] of stops) {
    const b = button(id, text, help, "stop");
    b.addEventListener("click", () => void attempt(`Stop (${text})`, async () => {
      const r = await motion.stop({ category });
      info(`${text}: taken at cycle ${r.requestCycle}`);
    }));
    stopRow.append(b);
  }

  const slider = gate(el("input", {
    id: "override", type: "range", title: "Speed override of programmed motions (0 % holds a motion on its path)",
    attrs: { min: "0", max: "100", step: "5" }, value: "100",
  }), { method: M.setSpeedOverride });
  const label = el("span", { id: "override-value", text: "100 %" });
  slider.addEventListener("input", () => { label.textContent = `${slider.value} %`; });
  slider.addEventListener("change", () => void attempt("SetSpeedOverride", async () => {
    // Lowering needs no lease; raising needs the live lease when one is held.
    const r = await motion.setSpeedOverride({
      leaseId: lease.leaseId(), speedOverridePercent: slider.valueAsNumber });
    info(`speed override ${r.speedOverridePercent} %`);
  }));
  store.on("state", () => {
    const p = store.state?.speedOverridePercent;
    if (p !== undefined && document.activeElement !== slider && slider.valueAsNumber !== p) {
      slider.value = String(p);
      label.textContent = `${Math.round(p)} %`;
    }
  });

  root.append(
    el("div", { cls: "row" }, acquire, release),
    el("div", { cls: "row" }, enable, disable, reset),
    stopRow,
    el("label", { cls: "row field" }, el("span", { text: "Speed override" }), slider, label),
  );
}
