// The jog pad: hold a button (or an arrow/WASD key) to move, joint or
// Cartesian, with the unary jog session (StartJog, UpdateJog, EndJog).
//
// The deadman, in the browser: the robot moves only while this tab keeps
// sending UpdateJog, at a quarter of the server's deadman timeout (so a
// lost update or two does not stop it). Releasing the button, a cancelled
// pointer, the window losing focus and the tab being hidden all end the jog
// (EndJog: brake to rest). When the page goes away (pagehide) nothing more
// can be sent reliably with the Authorization header, so the updates stop
// and the server's deadman brakes the robot within its timeout. A failed
// update (the network, the deadman, a stop) stops the updates too: the
// operator must press again.
import { durationMs } from "@bufbuild/protobuf/wkt";
import { JogMode, MotionService } from "@d2delta/client";
import { motion } from "./api.js";
import { gate } from "./gates.js";
import * as lease from "./lease.js";
import { attempt, info, showError } from "./messages.js";
import { metrics } from "./metrics.js";
import { store } from "./store.js";
import { el } from "./ui.js";

type Dir = [number, number];

interface Session { jogId: bigint; leaseId: string; timer: number; periodMs: number; mode: JogMode }

type PadMode = JogMode.JOINT | JogMode.CARTESIAN;
const LABELS: Record<PadMode, [string, string, string, string]> = {
  [JogMode.CARTESIAN]: ["-x", "+x", "+y", "-y"],
  [JogMode.JOINT]: ["θ1 -", "θ1 +", "θ4 +", "θ4 -"],
};
const DIRS: [string, Dir][] = [["jog-left", [-1, 0]], ["jog-right", [1, 0]], ["jog-up", [0, 1]], ["jog-down", [0, -1]]];

const held = new Map<string, Dir>();
let mode: JogMode = JogMode.CARTESIAN;
let speed = 0.5;
let session: Session | null = null;
let starting = false;
let inFlight = false;
let wayOut: HTMLElement | null = null;

/**
 * The pad's buttons that lead back inside from the edge a jog is held at,
 * most inward first: those whose direction has a positive share of the
 * server's way out (UpdateJogResponse.limit_inward, in the jog's axes).
 */
function wayOutButtons(padMode: JogMode, inward: { axis1: number; axis2: number }): string[] {
  const labels = LABELS[padMode as PadMode];
  return DIRS.map(([, d], i) => ({ label: labels[i]!, share: d[0] * inward.axis1 + d[1] * inward.axis2 }))
    .filter((b) => b.share > 0.1)
    .sort((a, b) => b.share - a.share)
    .map((b) => b.label);
}

/** Says which way is free from the edge the jog is (or was last) held at. */
function showWayOut(padMode: JogMode, limit: string, inward: { axis1: number; axis2: number } | undefined,
  last: boolean): void {
  if (!wayOut) return;
  const text = limit && inward
    ? `${last ? "Last held" : "Held"} at the ${limit}: the way out is ${wayOutButtons(padMode, inward).join(" or ")}` +
      ` (${inward.axis1.toFixed(2)}, ${inward.axis2.toFixed(2)})`
    : "";
  if (wayOut.textContent !== text) wayOut.textContent = text;
  wayOut.dataset["limit"] = limit && inward ? limit : "";
}

function wanted(): Dir {
  let a = 0, b = 0;
  for (const [x, y] of held.values()) { a += x; b += y; }
  const clamp = (v: number) => Math.max(-1, Math.min(1, v)) * speed;
  return [clamp(a), clamp(b)];
}

async function sync(): Promise<void> {
  const [a1, a2] = wanted();
  if (a1 === 0 && a2 === 0) {
    await end("released");
    return;
  }
  if (session) {
    await sendUpdate();
  } else if (!starting) {
    await start(a1, a2);
  }
}

async function start(a1: number, a2: number): Promise<void> {
  starting = true;
  try {
    const leaseId = lease.leaseId();
    const r = await motion.startJog({ leaseId, mode, axis1Fraction: a1, axis2Fraction: a2 });
    const deadman = r.deadmanTimeout ? durationMs(r.deadmanTimeout) : 200;
    const periodMs = Math.max(10, Math.min(50, deadman / 4));
    session = { jogId: r.jogId, leaseId, periodMs, mode, timer: window.setInterval(() => void sendUpdate(), periodMs) };
    showWayOut(mode, "", undefined, false);
    metrics.jogId = r.jogId.toString();
    metrics.leaseId = leaseId;
    info(`jog ${r.jogId} started (deadman ${deadman} ms, updates every ${periodMs} ms)`);
  } catch (error) {
    held.clear();
    showError("StartJog", error);
  } finally {
    starting = false;
  }
  // Released while the start was on its way.
  const [b1, b2] = wanted();
  if (session && b1 === 0 && b2 === 0) await end("released");
}

async function sendUpdate(): Promise<void> {
  const s = session;
  // One update at a time: a slow answer must not pile calls up (each one
  // re-arms the deadman; the next tick sends the latest fractions).
  if (!s || inFlight) return;
  inFlight = true;
  const [a1, a2] = wanted();
  try {
    const r = await motion.updateJog({ leaseId: s.leaseId, jogId: s.jogId, axis1Fraction: a1, axis2Fraction: a2 },
      { timeoutMs: 1000 });
    if (session === s) showWayOut(s.mode, r.limit, r.limitInward, false);
  } catch (error) {
    if (session === s) {
      stopSending();
      held.clear();
      showError(`UpdateJog (jog ${s.jogId} ended; press again)`, error);
    }
  } finally {
    inFlight = false;
  }
}

/** Stops the updates without a call (the server's deadman takes over). */
function stopSending(): void {
  if (session) clearInterval(session.timer);
  session = null;
}

async function end(why: string): Promise<void> {
  const s = session;
  if (!s) return;
  stopSending();
  await attempt("EndJog", async () => {
    const r = await motion.endJog({ leaseId: s.leaseId, jogId: s.jogId });
    metrics.jogEndReason = r.endReason;
    showWayOut(s.mode, r.lastLimit, r.lastLimitInward, true);
    info(`jog ${s.jogId} ended (${why}): ${r.endReason}; ${r.commands} commands` +
      (r.lastLimit ? `; held at ${r.lastLimit} ${r.limitHolds}x` : ""));
  });
}

/** Everything released at once (focus lost, tab hidden). */
function releaseAll(why: string): void {
  if (held.size === 0 && !session) return;
  held.clear();
  void end(why);
}

const keys: Record<string, Dir> = {
  ArrowLeft: [-1, 0], KeyA: [-1, 0], ArrowRight: [1, 0], KeyD: [1, 0],
  ArrowUp: [0, 1], KeyW: [0, 1], ArrowDown: [0, -1], KeyS: [0, -1],
};

function typing(target: EventTarget | null): boolean {
  return target instanceof HTMLInputElement || target instanceof HTMLTextAreaElement ||
    target instanceof HTMLSelectElement;
}

export function buildJogPad(root: HTMLElement): void {
  const req = {
    method: MotionService.method.startJog, lease: true,
    // Never disabled during a jog: a disabled button gets no pointerup.
    when: () => session || starting ? null : store.state && !store.state.enabled ? "enable the drives first" : null,
  };
  const buttons = DIRS.map(([id, dir]) => {
    const b = gate(el("button", { id, cls: `jog ${id}`, type: "button",
      title: "Hold to move; release to stop" }), req);
    b.addEventListener("pointerdown", (ev) => {
      if (b.disabled) return;
      b.setPointerCapture(ev.pointerId);
      held.set(id, dir);
      void sync();
    });
    const up = () => { if (held.delete(id)) void sync(); };
    b.addEventListener("pointerup", up);
    b.addEventListener("pointercancel", up);
    b.addEventListener("lostpointercapture", up);
    b.addEventListener("contextmenu", (ev) => ev.preventDefault());
    return b;
  });
  const relabel = () => {
    const l = LABELS[mode as PadMode];
    buttons.forEach((b, i) => { b.textContent = l[i]!; });
  };
  relabel();

  const modeSelect = el("select", { id: "jog-mode" },
    el("option", { value: String(JogMode.CARTESIAN), text: "Cartesian (x, y mm)" }),
    el("option", { value: String(JogMode.JOINT), text: "Joint (θ1, θ4)" }));
  modeSelect.addEventListener("change", () => {
    releaseAll("mode changed");
    mode = Number(modeSelect.value) as JogMode;
    relabel();
  });
  const speedInput = el("input", { id: "jog-speed", type: "range", value: "50",
    attrs: { min: "10", max: "100", step: "10" }, title: "Jog speed, % of the jog limit" });
  const speedLabel = el("span", { text: "50 %" });
  speedInput.addEventListener("input", () => {
    speed = speedInput.valueAsNumber / 100;
    speedLabel.textContent = `${speedInput.value} %`;
  });

  window.addEventListener("keydown", (ev) => {
    const dir = keys[ev.code];
    if (!dir || typing(ev.target) || ev.ctrlKey || ev.metaKey || ev.altKey) return;
    ev.preventDefault();
    if (ev.repeat || held.has(ev.code) || buttons[0]!.disabled) return;
    held.set(ev.code, dir);
    void sync();
  });
  window.addEventListener("keyup", (ev) => {
    if (held.delete(ev.code)) void sync();
  });
  window.addEventListener("blur", () => releaseAll("window lost focus"));
  document.addEventListener("visibilitychange", () => {
    // Deferred by a task: when the page is closing, pagehide follows in the
    // same task and stops the updates, so a closing page sends no EndJog
    // that might or might not leave (the deadman ends the jog, always the
    // same way); a tab that is only hidden gets its EndJog a moment later.
    if (document.visibilityState === "hidden") setTimeout(() => releaseAll("tab hidden"), 0);
  });
  window.addEventListener("pagehide", () => { held.clear(); stopSending(); });

  wayOut = el("p", { id: "jog-way-out", cls: "hint way-out", attrs: { "aria-live": "polite" } });
  root.append(
    el("div", { cls: "row" }, modeSelect),
    el("div", { cls: "jogpad" }, ...buttons),
    wayOut,
    el("label", { cls: "row field" }, el("span", { text: "Jog speed" }), speedInput, speedLabel),
    el("p", { cls: "hint", text: "Hold a button, or arrows / WASD. Release, leaving the window or hiding the tab stops the jog; a closed tab stops it by the server's deadman." }),
  );
}
