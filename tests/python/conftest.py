"""Fixtures: a real d2deltad on a free port for each test module.

The package under test is build/python (the staged package) unless
D2DELTA_PYTHON_INSTALLED=1, in which case the installed wheel is imported.
"""

import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(os.environ.get("D2DELTA_BUILD_DIR", ROOT / "build"))
if os.environ.get("D2DELTA_PYTHON_INSTALLED") != "1":
    sys.path.insert(0, str(BUILD / "python"))


class ServerProcess:
    """d2deltad on a free port. state_dir: its state directory (e.g. the
    same one again, to restart a server on its data); default a new
    temporary one."""

    def __init__(self, *extra_args, state_dir=None):
        self.state_dir = (str(state_dir) if state_dir is not None
                          else tempfile.mkdtemp(prefix="d2delta-state-"))
        self.proc = subprocess.Popen(
            [str(BUILD / "bin" / "d2deltad"), "--listen", "127.0.0.1:0",
             "--state-dir", self.state_dir, *extra_args],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if "listening on" not in line:
            self.proc.kill()
            raise RuntimeError("d2deltad did not start: " + line +
                               self.proc.stderr.read())
        self.target = line.split()[-1]

    def stop(self, sig=signal.SIGTERM, timeout=3.0):
        """Sends `sig`; returns (exit code, seconds it took)."""
        start = time.monotonic()
        self.proc.send_signal(sig)
        code = self.proc.wait(timeout=timeout)
        return code, time.monotonic() - start


@pytest.fixture(scope="module")
def server():
    s = ServerProcess()
    yield s
    if s.proc.poll() is None:
        s.stop()


@pytest.fixture
def robot(server):
    import d2delta
    with d2delta.connect(server.target) as r:
        yield r
