#include "http/tls_context.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>

namespace d2delta::server::http {
namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};

std::unique_ptr<BIO, BioFree> Bio(const std::string& pem) {
  return std::unique_ptr<BIO, BioFree>(
      BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

}  // namespace

// Never asks for a passphrase on the terminal (the key must be unencrypted:
// ResolveSettings checked it).
static int NoPassphrase(char*, int, int, void*) { return 0; }

bool ConfigureTls(SSL_CTX& ctx, const runtime::TlsSettings& tls,
                  std::string* error) {
  SSL_CTX_set_min_proto_version(&ctx, TLS1_2_VERSION);
  // Without it OpenSSL refuses TLS 1.2 session resumption whenever client
  // certificates are verified ("session id context uninitialized").
  static constexpr unsigned char kSessionContext[] = "d2deltad";
  SSL_CTX_set_session_id_context(&ctx, kSessionContext,
                                 sizeof(kSessionContext) - 1);
  // The chain: the server's certificate first, then its intermediates.
  auto chain = Bio(tls.cert_pem);
  std::unique_ptr<X509, X509Free> leaf(
      PEM_read_bio_X509(chain.get(), nullptr, nullptr, nullptr));
  if (leaf == nullptr || SSL_CTX_use_certificate(&ctx, leaf.get()) != 1) {
    *error = "tls.cert_file: the certificate does not load";
    return false;
  }
  while (X509* extra =
             PEM_read_bio_X509(chain.get(), nullptr, nullptr, nullptr)) {
    // The context owns `extra` from here on.
    if (SSL_CTX_add_extra_chain_cert(&ctx, extra) != 1) {
      X509_free(extra);
      *error = "tls.cert_file: an intermediate certificate does not load";
      return false;
    }
  }
  // The loops end on "no start line": not an error for the next caller.
  ERR_clear_error();
  auto key_bio = Bio(tls.key_pem);
  std::unique_ptr<EVP_PKEY, KeyFree> key(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, NoPassphrase, nullptr));
  if (key == nullptr || SSL_CTX_use_PrivateKey(&ctx, key.get()) != 1 ||
      SSL_CTX_check_private_key(&ctx) != 1) {
    *error = "tls.key_file: the key does not load or does not match";
    return false;
  }
  if (tls.client_ca_pem.empty()) {
    SSL_CTX_set_verify(&ctx, SSL_VERIFY_NONE, nullptr);
    return true;
  }
  X509_STORE* store = SSL_CTX_get_cert_store(&ctx);
  auto cas = Bio(tls.client_ca_pem);
  int loaded = 0;
  while (X509* ca = PEM_read_bio_X509(cas.get(), nullptr, nullptr, nullptr)) {
    std::unique_ptr<X509, X509Free> owned(ca);
    X509_STORE_add_cert(store, ca);
    SSL_CTX_add_client_CA(&ctx, ca);
    ++loaded;
  }
  ERR_clear_error();
  if (loaded == 0) {
    *error = "tls.client_ca_file: no certificate loads";
    return false;
  }
  SSL_CTX_set_verify(&ctx,
                     tls.require_client_cert
                         ? SSL_VERIFY_PEER | SSL_VERIFY_FAIL_IF_NO_PEER_CERT
                         : SSL_VERIFY_PEER,
                     nullptr);
  return true;
}

}  // namespace d2delta::server::http
