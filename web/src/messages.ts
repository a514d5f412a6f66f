// The operator's message log: every server error with its code, message,
// reason and facts (formatError), and what the HMI did.
import { describeError, formatError } from "@d2delta/client";
import { byId, el } from "./ui.js";

const MAX_LINES = 50;

function log(kind: "info" | "error", text: string): void {
  const box = byId("messages");
  const time = new Date().toLocaleTimeString();
  box.prepend(el("div", { cls: `msg ${kind}` }, el("span", { cls: "time", text: time }), " ", text));
  while (box.childElementCount > MAX_LINES) box.lastElementChild?.remove();
  if (kind === "error") {
    byId("last-error-text").textContent = text;
    byId("last-error").hidden = false;
  }
}

export function info(text: string): void {
  log("info", text);
}

export function showError(what: string, error: unknown): void {
  const e = describeError(error);
  log("error", `${what}: ${formatError(error)}`);
  byId("last-error").dataset["reason"] = e.reasonName;
}

/** Runs an operator action, showing its error (and returning undefined) if it fails. */
export async function attempt<T>(what: string, action: () => Promise<T>): Promise<T | undefined> {
  try {
    return await action();
  } catch (error) {
    showError(what, error);
    return undefined;
  }
}
