// Small DOM helpers: the HMI builds its panels from code (no framework:
// the bundle budget, and nothing to load but app.js and app.css). Nothing
// here sets inline style attributes or HTML: the page runs under a strict
// Content-Security-Policy (style-src 'self').

type Child = Node | string | null | undefined | false;

export interface ElOptions {
  id?: string;
  cls?: string;
  text?: string;
  title?: string;
  type?: string;
  value?: string;
  attrs?: Record<string, string>;
  on?: Partial<{ [K in keyof HTMLElementEventMap]: (ev: HTMLElementEventMap[K]) => void }>;
}

export function el<K extends keyof HTMLElementTagNameMap>(
  tag: K, options: ElOptions = {}, ...children: Child[]): HTMLElementTagNameMap[K] {
  const e = document.createElement(tag);
  if (options.id) e.id = options.id;
  if (options.cls) e.className = options.cls;
  if (options.text !== undefined) e.textContent = options.text;
  if (options.title) e.title = options.title;
  if (options.type) e.setAttribute("type", options.type);
  if (options.value !== undefined) (e as HTMLInputElement).value = options.value;
  for (const [k, v] of Object.entries(options.attrs ?? {})) e.setAttribute(k, v);
  for (const [name, handler] of Object.entries(options.on ?? {})) {
    e.addEventListener(name, handler as EventListener);
  }
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    e.append(c);
  }
  return e;
}

export function byId<T extends HTMLElement = HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`no element #${id}`);
  return e as T;
}

/** A labelled number input. */
export function numberField(label: string, id: string, value: number, step = "any"): {
  row: HTMLLabelElement; input: HTMLInputElement;
} {
  const input = el("input", { id, type: "number", value: String(value), attrs: { step } });
  const row = el("label", { cls: "field" }, el("span", { text: label }), input);
  return { row, input };
}

export function readNumber(input: HTMLInputElement): number {
  const v = input.valueAsNumber;
  if (!Number.isFinite(v)) throw new Error(`${input.id || "a field"}: not a number`);
  return v;
}

export function fmt(v: number | undefined, digits = 2): string {
  return v === undefined || !Number.isFinite(v) ? "-" : v.toFixed(digits);
}

export function clear(e: HTMLElement): void {
  e.replaceChildren();
}

/** A Duration in seconds, to the nanosecond (durationMs rounds to the millisecond). */
export function seconds(d: { seconds: bigint; nanos: number } | undefined): number {
  return d ? Number(d.seconds) + d.nanos / 1e9 : 0;
}
