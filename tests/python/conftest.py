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

    def __init__(self, *extra_args, state_dir=None, log_path=None):
        """log_path: the server's stderr goes to this file (read it with
        log()), for servers that log more than a pipe holds."""
        self.state_dir = (str(state_dir) if state_dir is not None
                          else tempfile.mkdtemp(prefix="d2delta-state-"))
        self.log_path = log_path
        stderr = (open(log_path, "w") if log_path is not None
                  else subprocess.PIPE)
        self.proc = subprocess.Popen(
            [str(BUILD / "bin" / "d2deltad"), "--listen", "127.0.0.1:0",
             "--state-dir", self.state_dir, *extra_args],
            stdout=subprocess.PIPE, stderr=stderr, text=True)
        if log_path is not None:
            stderr.close()
        line = self.proc.stdout.readline()
        if "listening on" not in line:
            self.proc.kill()
            self.proc.wait()
            raise RuntimeError("d2deltad did not start: " + line +
                               self.log())
        self.target = line.split()[-1]

    def log(self):
        """What the server wrote to stderr so far (all of it once it has
        exited, when stderr is a pipe)."""
        if self.log_path is not None:
            return pathlib.Path(self.log_path).read_text()
        return self.proc.stderr.read() if self.proc.poll() is not None else ""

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
