#!/usr/bin/python3
"""The docs test: every code block of the user docs runs, or says why not.

  /usr/bin/python3 scripts/docs_test.py [PAGE.md ...]   (default: all)

Reads README.md and docs/*.md (not docs/dev/), checks that every fence
carries a marker and that every relative link (of docs/dev/ too) leads to a
file (fails naming file:line otherwise), then runs the `run`
blocks against a fresh d2deltad (sim backend, empty state directory, no
authentication) on the documented defaults, gRPC 127.0.0.1:50051 and HTTP
127.0.0.1:8080, inside a private network namespace, and compares each
`text output` block with what the block before it printed. Each page, and
each language on it, starts with a fresh server. docs/dev/testing.md ("The
docs test") has the markers and the rules.

Environment: D2DELTA_BUILD_DIR (default build/): d2deltad, d2ctl, the
Python package and the generated TypeScript; D2DELTA_DOCS_PYTHON: a venv
(or a python) to run the python blocks with, e.g. the installed wheel's
(default /usr/bin/python3 with PYTHONPATH=BUILD/python); CI=true: what
would be skipped (no network namespace, no TypeScript package) fails;
D2DELTA_DOCS_SHOW=1: print what each bash block printed."""

import collections
import glob
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from docstest import (  # noqa: E402
    links, netns, run_bash, run_cpp, run_python, run_ts, ts_package, workdir)
from docstest.fences import RUN_LANGUAGES, MarkerError, read_blocks  # noqa: E402
from docstest.server import Server, ServerError  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CI = os.environ.get("CI") == "true"
# Settings of the developer's shell that would redirect the documented
# commands (d2ctl and the clients read them).
_CLEARED = ("D2DELTA_TARGET", "D2DELTA_TOKEN", "D2DELTA_TLS_CA",
            "D2DELTA_TLS_CERT", "D2DELTA_TLS_KEY", "PYTHONPATH")


def user_pages():
    return ["README.md"] + sorted(
        os.path.relpath(p, ROOT) for p in glob.glob(os.path.join(ROOT,
                                                                 "docs/*.md")))


def read_pages(pages):
    blocks, errors = {}, []
    for page in pages:
        with open(os.path.join(ROOT, page)) as f:
            text = f.read()
        try:
            blocks[page] = read_blocks(page, text)
        except MarkerError as e:
            errors.append(str(e))
    return blocks, errors


def broken_links(pages):
    """The relative links of the pages and of docs/dev/ that lead nowhere."""
    dev = sorted(os.path.relpath(p, ROOT) for p in glob.glob(
        os.path.join(ROOT, "docs/dev/*.md")))
    problems = []
    for page in list(pages) + [p for p in dev if p not in pages]:
        with open(os.path.join(ROOT, page)) as f:
            problems += links.broken(ROOT, page, f.read())
    return problems


def python_under_test(build_dir):
    """The interpreter for python blocks and the PYTHONPATH it needs."""
    given = os.environ.get("D2DELTA_DOCS_PYTHON")
    if given:
        if os.path.isdir(given):
            given = os.path.join(given, "bin", "python")
        return given, None
    return "/usr/bin/python3", os.path.join(build_dir, "python")


def counts_table(blocks):
    counts = collections.Counter()
    for page_blocks in blocks.values():
        for b in page_blocks:
            counts[(b.lang, b.kind)] += 1
    langs = sorted({lang for lang, _ in counts})
    lines = [f"{'language':<10} {'run':>5} {'no-run':>7}"]
    for lang in langs:
        lines.append(f"{lang:<10} {counts[(lang, 'run')]:>5} "
                     f"{counts[(lang, 'no-run')]:>7}")
    run = sum(n for (_, kind), n in counts.items() if kind == "run")
    no_run = sum(n for (_, kind), n in counts.items() if kind == "no-run")
    lines.append(f"{'all':<10} {run:>5} {no_run:>7}")
    return "\n".join(lines)


def skip_or_fail(why):
    if CI:
        print(f"docs test: FAILED (CI=true): {why}", file=sys.stderr)
        sys.exit(1)
    print(f"docs test: SKIPPED: {why}")
    sys.exit(0)


def block_env(build_dir):
    env = {k: v for k, v in os.environ.items() if k not in _CLEARED}
    env["PATH"] = os.path.join(build_dir, "bin") + os.pathsep + env["PATH"]
    env["D2DELTA_BUILD_DIR"] = build_dir
    return env


def run_language(lang, blocks, build_dir, env, cwd, python):
    if lang == "bash":
        return run_bash.run_page(blocks, env, cwd)
    if lang == "python":
        return run_python.run_page(blocks, python, env, cwd)
    if lang == "cpp":
        return run_cpp.run_page(blocks, build_dir, env, cwd)
    return run_ts.run_page(blocks, ROOT, build_dir, env, cwd)


def main(args):
    start = time.monotonic()
    pages = [os.path.relpath(os.path.abspath(p), ROOT) for p in args] or \
        user_pages()
    blocks, errors = read_pages(pages)
    if errors:
        print("docs test: FAILED: code blocks without a valid marker:\n" +
              "\n".join(errors), file=sys.stderr)
        return 1
    problems = broken_links(pages)
    if problems:
        print("docs test: FAILED: links that lead nowhere:\n" +
              "\n".join(problems), file=sys.stderr)
        return 1
    if not netns.inside():
        skip_or_fail("no private network namespace for the docs' server (" +
                     netns.reexec_inside() + ")")
    netns.bring_up_loopback()

    build_dir = os.path.abspath(os.environ.get("D2DELTA_BUILD_DIR") or
                                os.path.join(ROOT, "build"))
    for tool in ("d2deltad", "d2ctl"):
        if not os.path.exists(os.path.join(build_dir, "bin", tool)):
            print(f"docs test: FAILED: {build_dir}/bin/{tool} is not built",
                  file=sys.stderr)
            return 1
    python, python_path = python_under_test(build_dir)
    env = block_env(build_dir)
    python_env = dict(env, **({"PYTHONPATH": python_path} if python_path
                              else {}))
    ts_missing = ts_package.missing(ROOT, build_dir)
    if ts_missing and any(b.lang == "ts" and b.kind == "run"
                          for page in blocks.values() for b in page):
        if CI:
            print(f"docs test: FAILED (CI=true): ts blocks cannot run: "
                  f"missing {ts_missing}", file=sys.stderr)
            return 1
        print(f"docs test: ts blocks SKIPPED: missing {ts_missing}")

    failures = []
    server = Server(build_dir)
    for page, page_blocks in blocks.items():
        # One working directory per page: a block may read the files an
        # earlier block of the page wrote, in any language. The server's
        # state does not carry over from one language to the next.
        work = None
        for lang in RUN_LANGUAGES:
            runs = [b for b in page_blocks if b.kind == "run" and
                    b.lang == lang]
            if not runs or (lang == "ts" and ts_missing):
                continue
            print(f"{page}: {len(runs)} {lang} block(s)", flush=True)
            work = work or workdir.make(ROOT, build_dir)
            try:
                server.start()
            except ServerError as e:
                print(f"docs test: FAILED: {e}", file=sys.stderr)
                return 1
            try:
                for failure in run_language(
                        lang, runs, build_dir,
                        python_env if lang == "python" else env, work.name,
                        python):
                    if failure is not None:
                        failures.append(f"{failure}\n--- d2deltad's log:\n"
                                        f"{server.log().rstrip()}")
                        print(failure, file=sys.stderr, flush=True)
            finally:
                server.stop()
        if work is not None:
            work.cleanup()

    print("\n" + counts_table(blocks))
    took = time.monotonic() - start
    if failures:
        print(f"\ndocs test: FAILED: {len(failures)} block(s), in {took:.0f} "
              "s; each with the server's log:", file=sys.stderr)
        for failure in failures:
            print("\n" + failure, file=sys.stderr)
        return 1
    print(f"docs test: passed in {took:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
