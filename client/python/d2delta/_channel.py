"""The channel: plaintext or TLS, and the bearer token on every call
(docs/security.md). settings() reads the arguments and the environment the
same way for the sync and the asyncio client (defaults as d2ctl's)."""

import collections
import os
from typing import Any, List, NamedTuple, Optional, Tuple

import grpc

DEFAULT_TARGET = "127.0.0.1:50051"


class Settings(NamedTuple):
    target: str
    token: Optional[str]
    credentials: Optional[grpc.ChannelCredentials]  # None: plaintext
    options: List[Tuple[str, Any]]


class _CallDetails(
        collections.namedtuple(
            "_CallDetails",
            ("method", "timeout", "metadata", "credentials",
             "wait_for_ready", "compression")),
        grpc.ClientCallDetails):
    pass


def with_token(details: Any, token: str) -> Any:
    """The call details with `authorization: Bearer TOKEN` added (sync and
    asyncio interceptors alike)."""
    metadata = list(details.metadata or []) + [("authorization",
                                                "Bearer " + token)]
    return _CallDetails(details.method, details.timeout, metadata,
                        details.credentials,
                        getattr(details, "wait_for_ready", None),
                        getattr(details, "compression", None))


class _BearerToken(grpc.UnaryUnaryClientInterceptor,
                   grpc.UnaryStreamClientInterceptor,
                   grpc.StreamUnaryClientInterceptor,
                   grpc.StreamStreamClientInterceptor):
    """Adds the token to every call. An interceptor rather than call
    credentials, which gRPC sends only over TLS: on a loopback plaintext
    port the token must still reach the server."""

    def __init__(self, token: str) -> None:
        self._token = token

    def intercept_unary_unary(self, continuation: Any, details: Any,
                              request: Any) -> Any:
        return continuation(with_token(details, self._token), request)

    def intercept_unary_stream(self, continuation: Any, details: Any,
                               request: Any) -> Any:
        return continuation(with_token(details, self._token), request)

    def intercept_stream_unary(self, continuation: Any, details: Any,
                               requests: Any) -> Any:
        return continuation(with_token(details, self._token), requests)

    def intercept_stream_stream(self, continuation: Any, details: Any,
                                requests: Any) -> Any:
        return continuation(with_token(details, self._token), requests)


def _read(path: str, what: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as error:
        raise ValueError(f"{what} {path!r} cannot be read: "
                         f"{error.strerror}") from None


def settings(target: Optional[str], token: Optional[str] = None,
             tls: Optional[bool] = None, tls_ca: Optional[str] = None,
             tls_cert: Optional[str] = None, tls_key: Optional[str] = None,
             tls_server_name: Optional[str] = None) -> Settings:
    """Unset arguments come from the environment: D2DELTA_TARGET (else
    127.0.0.1:50051), D2DELTA_TOKEN, D2DELTA_TLS_CA, D2DELTA_TLS_CERT,
    D2DELTA_TLS_KEY, D2DELTA_TLS_SERVER_NAME (as for d2ctl). TLS is on when
    `tls` is true or any TLS file or name is given."""
    env = os.environ.get
    target = target or env("D2DELTA_TARGET") or DEFAULT_TARGET
    token = token if token is not None else env("D2DELTA_TOKEN") or None
    tls_ca = tls_ca or env("D2DELTA_TLS_CA")
    tls_cert = tls_cert or env("D2DELTA_TLS_CERT")
    tls_key = tls_key or env("D2DELTA_TLS_KEY")
    tls_server_name = tls_server_name or env("D2DELTA_TLS_SERVER_NAME")
    options: List[Tuple[str, Any]] = [
        ("grpc.max_receive_message_length", 64 << 20)]
    credentials = None
    if tls or tls_ca or tls_cert or tls_key or tls_server_name:
        if bool(tls_cert) != bool(tls_key):
            raise ValueError("tls_cert and tls_key go together (the client "
                             "certificate and its key)")
        credentials = grpc.ssl_channel_credentials(
            root_certificates=_read(tls_ca, "tls_ca") if tls_ca else None,
            private_key=_read(tls_key, "tls_key") if tls_key else None,
            certificate_chain=_read(tls_cert, "tls_cert") if tls_cert
            else None)
        if tls_server_name:
            options.append(("grpc.ssl_target_name_override", tls_server_name))
    return Settings(target, token, credentials, options)


def make_channel(target: Optional[str], token: Optional[str] = None,
                 tls: Optional[bool] = None, tls_ca: Optional[str] = None,
                 tls_cert: Optional[str] = None, tls_key: Optional[str] = None,
                 tls_server_name: Optional[str] = None
                 ) -> Tuple[grpc.Channel, grpc.Channel]:
    """(channel to use, channel to close) of the sync client."""
    s = settings(target, token, tls, tls_ca, tls_cert, tls_key,
                 tls_server_name)
    if s.credentials is not None:
        base = grpc.secure_channel(s.target, s.credentials, s.options)
    else:
        base = grpc.insecure_channel(s.target, s.options)
    if not s.token:
        return base, base
    return grpc.intercept_channel(base, _BearerToken(s.token)), base
