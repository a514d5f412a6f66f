"""A fresh d2deltad for each page: simulated backend, an empty state
directory of its own, no authentication, on the documented defaults."""

import os
import socket
import subprocess
import tempfile
import time

GRPC_ADDRESS = ("127.0.0.1", 50051)
HTTP_ADDRESS = ("127.0.0.1", 8080)


class ServerError(Exception):
    pass


def _accepts(address):
    try:
        with socket.create_connection(address, timeout=0.2):
            return True
    except OSError:
        return False


class Server:
    def __init__(self, build_dir):
        self._binary = os.path.join(build_dir, "bin", "d2deltad")
        self._process = None
        self._dir = None

    def start(self):
        self._dir = tempfile.TemporaryDirectory(prefix="d2delta-docs-server-")
        self.log_path = os.path.join(self._dir.name, "d2deltad.log")
        log = open(self.log_path, "w")
        self._process = subprocess.Popen(
            [self._binary, "--backend", "sim",
             "--listen", "%s:%d" % GRPC_ADDRESS,
             "--http-listen", "%s:%d" % HTTP_ADDRESS,
             "--state-dir", os.path.join(self._dir.name, "state")],
            stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        log.close()
        deadline = time.monotonic() + 30
        while not (_accepts(GRPC_ADDRESS) and _accepts(HTTP_ADDRESS)):
            if self._process.poll() is not None:
                raise ServerError("d2deltad exited at start:\n" + self.log())
            if time.monotonic() > deadline:
                self.stop()
                raise ServerError("d2deltad did not listen within 30 s:\n" +
                                  self.log())
            time.sleep(0.05)

    def log(self):
        with open(self.log_path, errors="replace") as f:
            return f.read()

    def stop(self):
        if self._process is not None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
            self._process = None
        if self._dir is not None:
            self._dir.cleanup()
            self._dir = None
