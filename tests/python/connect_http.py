"""A minimal Connect-protocol client over urllib for the tests: what any
language without gRPC does (POST JSON or binary proto, GET, read the
streaming envelopes). Written from the protocol's text
(connectrpc.com/docs/protocol), not from the server's code."""

import base64
import json
import struct
import urllib.error
import urllib.parse
import urllib.request

# Connect code names -> gRPC code names (the protocol's table).
GRPC_NAME = {
    "canceled": "CANCELLED", "unknown": "UNKNOWN",
    "invalid_argument": "INVALID_ARGUMENT",
    "deadline_exceeded": "DEADLINE_EXCEEDED", "not_found": "NOT_FOUND",
    "already_exists": "ALREADY_EXISTS",
    "permission_denied": "PERMISSION_DENIED",
    "resource_exhausted": "RESOURCE_EXHAUSTED",
    "failed_precondition": "FAILED_PRECONDITION", "aborted": "ABORTED",
    "out_of_range": "OUT_OF_RANGE", "unimplemented": "UNIMPLEMENTED",
    "internal": "INTERNAL", "unavailable": "UNAVAILABLE",
    "data_loss": "DATA_LOSS", "unauthenticated": "UNAUTHENTICATED",
}


class ConnectError(Exception):
    """A Connect error: HTTP status, code name, message, details."""

    def __init__(self, http_status, body):
        self.http_status = http_status
        self.body = body
        self.code = body.get("code", "")
        self.message = body.get("message", "")
        self.details = body.get("details", [])
        super().__init__(f"{http_status} {self.code}: {self.message}")

    def error_info(self):
        """The google.rpc.ErrorInfo detail's debug form (reason,
        metadata), or {}."""
        for d in self.details:
            if d.get("type") == "google.rpc.ErrorInfo":
                return d.get("debug", {})
        return {}

    @property
    def reason(self):
        return self.error_info().get("reason", "")

    @property
    def metadata(self):
        return self.error_info().get("metadata", {})


def headers_for(token=None, content_type="application/json", extra=None):
    h = {"Content-Type": content_type, "Connect-Protocol-Version": "1"}
    if token is not None:
        h["Authorization"] = f"Bearer {token}"
    h.update(extra or {})
    return h


def post(url, path, body=b"{}", token=None,
         content_type="application/json", timeout=10, extra_headers=None):
    """POST a unary call. Returns (HTTP status, headers, raw body)."""
    if isinstance(body, (dict, list)):
        body = json.dumps(body).encode()
    req = urllib.request.Request(
        url.rstrip("/") + path, data=body, method="POST",
        headers=headers_for(token, content_type, extra_headers))
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.headers, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.headers, e.read()


def call(url, path, message=None, token=None, timeout=10,
         extra_headers=None):
    """A unary call with JSON; returns the response as a dict or raises
    ConnectError."""
    status, headers, body = post(url, path, message or {}, token,
                                 timeout=timeout, extra_headers=extra_headers)
    if status != 200:
        raise ConnectError(status, json.loads(body))
    assert headers["Content-Type"].startswith("application/json"), headers
    return json.loads(body)


def get(url, path, message=None, encoding="json", use_base64=False,
        token=None, timeout=10):
    """A GET call. Returns (HTTP status, raw body)."""
    if encoding == "json":
        raw = json.dumps(message or {}).encode()
    else:
        raw = message or b""
    params = {"connect": "v1", "encoding": encoding}
    if use_base64:
        params["base64"] = "1"
        params["message"] = base64.urlsafe_b64encode(raw).decode().rstrip("=")
    else:
        params["message"] = raw.decode()
    req = urllib.request.Request(
        url.rstrip("/") + path + "?" + urllib.parse.urlencode(params),
        headers={} if token is None else {"Authorization": f"Bearer {token}"})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def envelope(payload, flags=0):
    return bytes([flags]) + struct.pack(">I", len(payload)) + payload


class Stream:
    """A server stream with JSON envelopes; iterate for the messages (dicts);
    .end is the end-of-stream message ({} or {"error": ...}) after it."""

    def __init__(self, url, path, message=None, token=None, timeout=10,
                 raw_body=None, content_type="application/connect+json"):
        body = raw_body if raw_body is not None else envelope(
            json.dumps(message or {}).encode())
        req = urllib.request.Request(
            url.rstrip("/") + path, data=body, method="POST",
            headers=headers_for(token, content_type))
        self.end = None
        self.response = urllib.request.urlopen(req, timeout=timeout)
        self.status = self.response.status
        self.headers = self.response.headers

    def read_envelope(self):
        header = self.response.read(5)
        if len(header) < 5:
            raise EOFError("the stream ended without an end-of-stream message")
        (n,) = struct.unpack(">I", header[1:])
        return header[0], self.response.read(n)

    def __iter__(self):
        while True:
            flags, payload = self.read_envelope()
            if flags & 0x02:
                self.end = json.loads(payload)
                return
            yield json.loads(payload)

    def first(self):
        """The first message, or None if the stream ended (see .end)."""
        for m in self:
            return m
        return None

    def error(self):
        """The end message's error as a ConnectError, or None."""
        if self.end and "error" in self.end:
            return ConnectError(200, self.end["error"])
        return None

    def close(self):
        self.response.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
