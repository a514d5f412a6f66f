"""Runs one command of a runner (a compiler, a bundler, the built program):
its status and what it printed, stdout and stderr together."""

import subprocess


def run(cmd, cwd, env, timeout_s):
    """(exit status or None if it took more than timeout_s, output)."""
    try:
        done = subprocess.run(cmd, cwd=cwd, env=env, stdin=subprocess.DEVNULL,
                              stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True,
                              errors="replace", timeout=timeout_s)
        return done.returncode, done.stdout
    except subprocess.TimeoutExpired as e:
        out = e.stdout or ""
        if isinstance(out, bytes):
            out = out.decode(errors="replace")
        return None, out + f"\n(took more than {timeout_s} s)"
