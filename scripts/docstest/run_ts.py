"""Runs a page's ts blocks: concatenated in order into one ES module,
type-checked by the repository's TypeScript (node_modules/.bin/tsc, strict)
against the client package (@d2delta/client, ts_package.py), bundled by
esbuild (Node 20 does not run .ts) and run with node."""

import json
import os
import re
import tempfile

from . import process, ts_package
from .report import Failure

TIMEOUT_S = 300
_MARK = "\x1fd2delta-docs-block "


def _module(blocks):
    """The module's text and, per module line, (block, page line)."""
    lines, where = [], []
    for i, block in enumerate(blocks):
        lines.append(f"console.log({json.dumps(_MARK + str(i))});")
        where.append((block, block.line))
        for k, line in enumerate(block.text.rstrip("\n").split("\n")):
            lines.append(line)
            where.append((block, block.line + 1 + k))
    lines.append("export {};")  # a module even when no block imports
    return "\n".join(lines) + "\n", where


def _tsconfig(paths):
    options = {"target": "ES2022", "module": "ESNext",
               "moduleResolution": "bundler", "lib": ["ES2022", "DOM"],
               "types": ["node"], "strict": True, "noEmit": True,
               "skipLibCheck": True}
    if paths:
        options["paths"] = paths
    return {"compilerOptions": options, "files": ["page.mts"]}


def _run(cmd, cwd, env):
    return process.run(cmd, cwd, env, TIMEOUT_S)


def run_page(blocks, root, build_dir, env, cwd):
    """Yields one Failure or None per block that ran."""
    text, where = _module(blocks)
    with tempfile.TemporaryDirectory(prefix="d2delta-docs-ts-") as tmp:
        paths = ts_package.install(root, build_dir, tmp)
        with open(os.path.join(tmp, "page.mts"), "w") as f:
            f.write(text)
        with open(os.path.join(tmp, "tsconfig.json"), "w") as f:
            json.dump(_tsconfig(paths), f, indent=1)
        bin_dir = os.path.join(root, "node_modules", ".bin")
        status, out = _run([os.path.join(bin_dir, "tsc"), "-p", "."], tmp,
                           env)
        if status != 0:
            # page.mts(LINE,COL): error ... -> the block and its page line
            first = re.search(r"page\.mts\((\d+),", out)
            block, line = where[int(first.group(1)) - 1] if first else (
                blocks[0], blocks[0].line)
            yield Failure(block, f"tsc --strict failed (first error at "
                          f"{block.path}:{line})", out)
            return
        status, out = _run(
            [os.path.join(bin_dir, "esbuild"), "page.mts", "--bundle",
             "--platform=node", "--format=esm", "--log-level=warning",
             "--tsconfig=tsconfig.json", "--outfile=page.mjs"], tmp, env)
        if status != 0:
            yield Failure(blocks[0], "esbuild failed", out)
            return
        status, out = _run(["node", os.path.join(tmp, "page.mjs")], cwd, env)
    # Split what node printed at the blocks' marks.
    outputs, current = {}, None
    for line in out.splitlines(keepends=True):
        if line.startswith(_MARK):
            current = int(line[len(_MARK):])
            outputs[current] = ""
        elif current is not None:
            outputs[current] += line
    for i, block in enumerate(blocks):
        if i not in outputs:
            return
        last = i == max(outputs)
        if last and status != 0:
            yield Failure(block, f"node exited with status {status}",
                          outputs[i])
            return
        yield Failure.from_output_check(block, outputs[i])
    if status != 0 and not outputs:
        yield Failure(blocks[0], f"node exited with status {status}", out)
