"""The channel: plaintext or TLS, and the bearer token on every call
(docs/security.md)."""

import collections
import os

import grpc


class _CallDetails(
        collections.namedtuple(
            "_CallDetails",
            ("method", "timeout", "metadata", "credentials",
             "wait_for_ready", "compression")),
        grpc.ClientCallDetails):
    pass


class _BearerToken(grpc.UnaryUnaryClientInterceptor,
                   grpc.UnaryStreamClientInterceptor,
                   grpc.StreamUnaryClientInterceptor,
                   grpc.StreamStreamClientInterceptor):
    """Adds `authorization: Bearer TOKEN` to every call. An interceptor
    rather than call credentials, which gRPC sends only over TLS: on a
    loopback plaintext port the token must still reach the server."""

    def __init__(self, token):
        self._header = ("authorization", "Bearer " + token)

    def _details(self, d):
        metadata = list(d.metadata or []) + [self._header]
        return _CallDetails(d.method, d.timeout, metadata, d.credentials,
                            getattr(d, "wait_for_ready", None),
                            getattr(d, "compression", None))

    def intercept_unary_unary(self, continuation, details, request):
        return continuation(self._details(details), request)

    def intercept_unary_stream(self, continuation, details, request):
        return continuation(self._details(details), request)

    def intercept_stream_unary(self, continuation, details, requests):
        return continuation(self._details(details), requests)

    def intercept_stream_stream(self, continuation, details, requests):
        return continuation(self._details(details), requests)


def _read(path, what):
    try:
        with open(path, "rb") as f:
            return f.read()
    except OSError as error:
        raise ValueError(f"{what} {path!r} cannot be read: "
                         f"{error.strerror}") from None


def make_channel(target, token=None, tls=None, tls_ca=None, tls_cert=None,
                 tls_key=None, tls_server_name=None):
    """(channel to use, channel to close). Unset arguments come from the
    environment: D2DELTA_TOKEN, D2DELTA_TLS_CA, D2DELTA_TLS_CERT,
    D2DELTA_TLS_KEY, D2DELTA_TLS_SERVER_NAME (as for d2ctl). TLS is on when
    `tls` is true or any TLS file or name is given."""
    env = os.environ.get
    token = token if token is not None else env("D2DELTA_TOKEN") or None
    tls_ca = tls_ca or env("D2DELTA_TLS_CA")
    tls_cert = tls_cert or env("D2DELTA_TLS_CERT")
    tls_key = tls_key or env("D2DELTA_TLS_KEY")
    tls_server_name = tls_server_name or env("D2DELTA_TLS_SERVER_NAME")
    options = [("grpc.max_receive_message_length", 64 << 20)]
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
        base = grpc.secure_channel(target, credentials, options)
    else:
        base = grpc.insecure_channel(target, options)
    if not token:
        return base, base
    return grpc.intercept_channel(base, _BearerToken(token)), base
