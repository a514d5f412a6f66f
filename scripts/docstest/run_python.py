"""Runs a page's python blocks in one process of the Python under test
(python_page_driver.py)."""

import json
import os
import subprocess
import tempfile

from .report import Failure

TIMEOUT_S = 300
_DRIVER = os.path.join(os.path.dirname(__file__), "python_page_driver.py")


def run_page(blocks, python, env, cwd):
    """Yields one Failure or None per block that ran."""
    with tempfile.TemporaryDirectory(prefix="d2delta-docs-py-") as tmp:
        blocks_path = os.path.join(tmp, "blocks.json")
        results_path = os.path.join(tmp, "results.json")
        with open(blocks_path, "w") as f:
            json.dump([{"path": b.path, "line": b.line, "text": b.text}
                       for b in blocks], f)
        try:
            done = subprocess.run(
                [python, _DRIVER, blocks_path, results_path], cwd=cwd,
                env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                stderr=subprocess.STDOUT, text=True, errors="replace",
                timeout=TIMEOUT_S)
            printed = done.stdout
        except subprocess.TimeoutExpired:
            printed = f"the page's python blocks took more than {TIMEOUT_S} s"
        results = []
        if os.path.exists(results_path):
            with open(results_path) as f:
                results = json.load(f)
    for i, block in enumerate(blocks):
        if i >= len(results):
            if i == len(results) and (not results or results[-1]["ok"]):
                # The process ended inside this block (a crash, a timeout).
                yield Failure(block, "the python process ended in this "
                              "block", printed)
            return
        result = results[i]
        if not result["ok"]:
            yield Failure(block, "raised", result["output"])
            return
        yield Failure.from_output_check(block, result["output"])
