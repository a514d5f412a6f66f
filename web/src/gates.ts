// Controls the caller cannot use are disabled, with the reason as their
// tooltip (and data-reason, which the browser test reads): the role from
// the method's (d2delta.v1.minimum_role) option, the lease, and any other
// condition a panel states.
import type { DescMethod } from "@bufbuild/protobuf";
import { Role, minimumRole, roleName } from "@d2delta/client";
import { store } from "./store.js";

export interface Requirement {
  /** The method the control calls: its least role. */
  method: DescMethod;
  /** Needs this tab's lease. */
  lease?: boolean;
  /** Another reason to disable it now, or null. */
  when?: () => string | null;
}

type Control = HTMLButtonElement | HTMLInputElement | HTMLSelectElement;

interface Gated { control: Control; req: Requirement; help: string; transient: boolean }

let gated: Gated[] = [];

function reasonFor(req: Requirement): string | null {
  const need = minimumRole(req.method);
  if (store.role === Role.UNSPECIFIED) return "checking this login's role";
  if (store.role < need) {
    return `needs the ${roleName(need)} role (this login is ${roleName(store.role)})`;
  }
  if (req.lease && !store.lease) {
    const holder = store.state?.leaseHolder ?? "";
    return holder ? `needs the lease (held by ${holder})` : "needs the lease: Acquire lease first";
  }
  return req.when ? req.when() : null;
}

function apply(g: Gated): void {
  const reason = reasonFor(g.req);
  const disabled = reason !== null;
  if (g.control.disabled !== disabled) g.control.disabled = disabled;
  const title = reason ?? g.help;
  if (g.control.title !== title) g.control.title = title;
  if ((g.control.dataset["reason"] ?? "") !== (reason ?? "")) {
    if (reason === null) delete g.control.dataset["reason"];
    else g.control.dataset["reason"] = reason;
  }
}

/**
 * Gates a control. A transient one (a list row's button, rebuilt with its
 * list) is forgotten once it has left the page.
 */
export function gate<T extends Control>(control: T, req: Requirement, transient = false): T {
  const g = { control, req, help: control.title, transient };
  gated.push(g);
  apply(g);
  return control;
}

export function refreshGates(): void {
  // Called synchronously after a list is rebuilt, so a new row is already attached.
  gated = gated.filter((g) => !g.transient || g.control.isConnected);
  for (const g of gated) apply(g);
}

for (const topic of ["role", "lease", "state"] as const) store.on(topic, refreshGates);
