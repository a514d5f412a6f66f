"""Fixtures: a real d2deltad on a free port for each test module.

The package under test is build/python (the staged package) unless
D2DELTA_PYTHON_INSTALLED=1, in which case the installed wheel is imported.
"""

import datetime
import os
import pathlib
import re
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


def log_time_s(log, pattern):
    """The time (s since the epoch) of the first d2deltad log line matching
    `pattern`; the lines start with an ISO 8601 UTC time in milliseconds."""
    for line in log.splitlines():
        if re.search(pattern, line):
            stamp = line.split()[0].rstrip("Z")
            return datetime.datetime.fromisoformat(stamp).replace(
                tzinfo=datetime.timezone.utc).timestamp()
    raise AssertionError(f"no log line matches {pattern!r}")


def shutdown_seconds(log):
    """From SIGTERM to the server's last line, by the server's own log (so
    the time the test process takes to see the exit does not count)."""
    return log_time_s(log, r"\bstopped$") - log_time_s(log, r"stop signal=15")


def skip_or_fail(reason):
    """For a test that cannot run because a tool is missing or did not
    start: skips, except with CI=true (.ci/run), where it fails, so that CI
    is never green without the coverage it claims (docs/dev/testing.md)."""
    if os.environ.get("CI") == "true":
        pytest.fail(f"{reason} (CI=true: a missing tool is a failure)")
    pytest.skip(reason)


class ServerProcess:
    """d2deltad on a free port. state_dir: its state directory (e.g. the
    same one again, to restart a server on its data); default a new
    temporary one."""

    def __init__(self, *extra_args, state_dir=None, log_path=None,
                 http=None):
        """log_path: the server's stderr goes to this file (read it with
        log()), for servers that log more than a pipe holds. http: whether
        the server serves HTTP (default: when --http-listen is given); its
        URL is then self.http_url."""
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
        self.http_url = None
        if http or (http is None and "--http-listen" in extra_args):
            line = self.proc.stdout.readline()
            if "http listening on" not in line:
                self.proc.kill()
                self.proc.wait()
                raise RuntimeError("d2deltad did not serve HTTP: " + line +
                                   self.log())
            self.http_url = line.split()[-1]

    def log(self):
        """What the server wrote to stderr so far (all of it once it has
        exited, when stderr is a pipe)."""
        if self.log_path is not None:
            return pathlib.Path(self.log_path).read_text()
        return self.proc.stderr.read() if self.proc.poll() is not None else ""

    def stop(self, sig=signal.SIGTERM, timeout=10.0):
        """Sends `sig`; returns (exit code, seconds it took). The timeout
        only catches a hang: the 3 s shutdown budget is judged by the
        server's own log (shutdown_seconds), not by this wall clock."""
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
