"""Runs the docs test in a private network namespace of its own.

The pages document the default addresses (gRPC 127.0.0.1:50051, HTTP
127.0.0.1:8080), and their commands use them as written; in a namespace of
its own the test's server can listen there without ever colliding with a
server the developer runs on the same machine."""

import os
import shutil
import subprocess
import sys

_MARK = "D2DELTA_DOCS_TEST_NETNS"


def inside():
    return os.environ.get(_MARK) == "1"


def reexec_inside():
    """Re-runs this program under unshare; returns only when that failed
    before the program started, with the reason."""
    unshare = shutil.which("unshare")
    if not unshare:
        return "unshare (util-linux) is not installed"
    env = dict(os.environ, **{_MARK: "1"})
    # Root keeps its capabilities in a new network namespace; anyone else
    # needs a user namespace too (-r: mapped to root inside it).
    options = ["--net"] if os.geteuid() == 0 else ["--net", "--map-root-user"]
    probe = subprocess.run([unshare, *options, "true"], capture_output=True,
                           text=True)
    if probe.returncode != 0:
        return (f"unshare {' '.join(options)} failed: "
                f"{probe.stderr.strip() or probe.returncode}")
    result = subprocess.run([unshare, *options, sys.executable, *sys.argv],
                            env=env)
    sys.exit(result.returncode)


def bring_up_loopback():
    """A new namespace's lo is down: nothing could listen on 127.0.0.1."""
    ip = shutil.which("ip") or "/usr/sbin/ip"
    subprocess.run([ip, "link", "set", "lo", "up"], check=True)
