// What the panels share: who is logged in, the robot, the live state, the
// lease, the plan preview. Panels subscribe to a topic and redraw.
import {
  Role,
  type GetRobotInfoResponse, type LeaseMessage, type RobotState, type TaughtPoint,
  type ToolPoint,
} from "@d2delta/client";

export type Topic = "role" | "info" | "state" | "lease" | "connection" | "preview" | "points";
export type Connection = "connecting" | "live" | "reconnecting";

export interface Workspace {
  /** With the default singularity margins: where motion may go. */
  outer: ToolPoint[];
  holes: ToolPoint[][];
  /** Without margins: the reach of the arms within the joint limits. */
  rawOuter: ToolPoint[];
}

export interface Preview {
  path: ToolPoint[];
  label: string;
}

class Store {
  role: Role = Role.UNSPECIFIED;
  /** How the role was found, for the header's tooltip. */
  roleSource = "";
  info: GetRobotInfoResponse | undefined;
  workspace: Workspace | undefined;
  state: RobotState | undefined;
  lease: LeaseMessage | null = null;
  connection: Connection = "connecting";
  connectionDetail = "";
  preview: Preview | null = null;
  points: TaughtPoint[] = [];

  private listeners = new Map<Topic, Set<() => void>>();

  on(topic: Topic, listener: () => void): void {
    let set = this.listeners.get(topic);
    if (!set) this.listeners.set(topic, (set = new Set()));
    set.add(listener);
  }

  emit(topic: Topic): void {
    for (const l of this.listeners.get(topic) ?? []) l();
  }
}

export const store = new Store();
