"""Runs a page's bash blocks, each on its own, with bash -euo pipefail:
the first failing command fails the block, as a reader would notice."""

import os
import subprocess

from .report import Failure

TIMEOUT_S = 120
# D2DELTA_DOCS_SHOW=1: print every block's output (for writing a page's
# text output blocks).
_SHOW = os.environ.get("D2DELTA_DOCS_SHOW") == "1"


def run_page(blocks, env, cwd):
    """Yields one Failure or None per block."""
    for block in blocks:
        try:
            done = subprocess.run(
                ["bash", "-euo", "pipefail", "-c", block.text], cwd=cwd,
                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT, text=True, errors="replace",
                timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired as e:
            out = e.stdout or ""
            if isinstance(out, bytes):
                out = out.decode(errors="replace")
            yield Failure(block, f"did not end within {TIMEOUT_S} s (if it "
                          "never returns, mark it no-run)", out)
            continue
        if _SHOW:
            print(f"--- {block.where} (exit {done.returncode}):\n"
                  f"{done.stdout}", flush=True)
        if done.returncode != block.exit_status:
            yield Failure(block, f"exit status {done.returncode}, expected "
                          f"{block.exit_status}", done.stdout)
            continue
        yield Failure.from_output_check(block, done.stdout)
