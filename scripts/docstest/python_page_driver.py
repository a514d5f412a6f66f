"""Runs in the Python under test (the wheel's venv, or build/python): a
page's python blocks in order, in one namespace, as a reader pasting them
one after the other into one interpreter would.

  python python_page_driver.py BLOCKS.json RESULTS.json

Each block's stdout and stderr are kept apart, for its text output check;
the first failing block ends the page (the later ones build on it)."""

import contextlib
import io
import json
import sys
import traceback


def main(blocks_path, results_path):
    with open(blocks_path) as f:
        blocks = json.load(f)
    namespace = {"__name__": "__main__"}
    results = []
    for block in blocks:
        # Blank lines first, so that a traceback names the page's own line.
        code = "\n" * block["line"] + block["text"]
        captured = io.StringIO()
        ok = True
        with contextlib.redirect_stdout(captured), \
                contextlib.redirect_stderr(captured):
            try:
                exec(compile(code, block["path"], "exec"), namespace)
            except BaseException:  # SystemExit too: a block must not exit
                traceback.print_exc()
                ok = False
        results.append({"ok": ok, "output": captured.getvalue()})
        if not ok:
            break
    with open(results_path, "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
