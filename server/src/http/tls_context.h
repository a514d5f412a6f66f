#ifndef D2DELTA_SERVER_SRC_HTTP_TLS_CONTEXT_H_
#define D2DELTA_SERVER_SRC_HTTP_TLS_CONTEXT_H_

// Internal: the HTTPS listener's OpenSSL context from the same TLS settings
// as gRPC's (docs/security.md): the certificate chain and key, TLS 1.2 or
// newer, and client certificates of the configured CA requested or
// required.

#include <openssl/ssl.h>

#include <string>

#include "d2delta/runtime/config.h"

namespace d2delta::server::http {

/// Configures `ctx`. @return false with *error set when a PEM text does not
/// load (ResolveSettings has checked them, so this means a bug).
bool ConfigureTls(SSL_CTX& ctx, const runtime::TlsSettings& tls,
                  std::string* error);

}  // namespace d2delta::server::http

#endif  // D2DELTA_SERVER_SRC_HTTP_TLS_CONTEXT_H_
