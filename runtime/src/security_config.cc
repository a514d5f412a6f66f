#include "security_config.h"

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "config_error.h"
#include "d2delta/runtime/audit_log.h"
#include "d2delta/util/error_info.h"
#include "d2delta/util/file_text.h"

namespace d2delta::runtime {
namespace {

absl::StatusOr<std::string> ReadPem(absl::string_view source,
                                    absl::string_view key,
                                    const std::string& path) {
  absl::StatusOr<std::string> text = util::ReadFileText(path, "file");
  if (!text.ok()) return ConfigError(source, key, text.status().message());
  return text;
}

std::string OpenSslError() {
  const unsigned long code = ERR_get_error();  // NOLINT: OpenSSL's type.
  ERR_clear_error();
  if (code == 0) return "no PEM block found";
  char buffer[256];
  ERR_error_string_n(code, buffer, sizeof(buffer));
  return buffer;
}

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Bio = std::unique_ptr<BIO, BioFree>;

Bio MemoryBio(const std::string& pem) {
  return Bio(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// The first certificate of a PEM text, checked to be in its validity period.
absl::Status CheckCertificate(absl::string_view source, absl::string_view key,
                              const std::string& path, const std::string& pem,
                              std::unique_ptr<X509, X509Free>* out) {
  Bio bio = MemoryBio(pem);
  std::unique_ptr<X509, X509Free> cert(
      PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr));
  if (cert == nullptr) {
    return ConfigError(source, key,
                       absl::StrCat("\"", path, "\" holds no PEM certificate (",
                                    OpenSslError(), ")"));
  }
  if (X509_cmp_current_time(X509_get0_notAfter(cert.get())) < 0) {
    return ConfigError(source, key,
                       absl::StrCat("the certificate in \"", path,
                                    "\" has expired: renew it"));
  }
  if (X509_cmp_current_time(X509_get0_notBefore(cert.get())) > 0) {
    return ConfigError(source, key,
                       absl::StrCat("the certificate in \"", path,
                                    "\" is not valid yet (clock?)"));
  }
  if (out != nullptr) *out = std::move(cert);
  return absl::OkStatus();
}

absl::Status ResolveTls(const config::v1::Tls& tls, absl::string_view source,
                        TlsSettings* out) {
  if (tls.cert_file().empty() || tls.key_file().empty()) {
    return ConfigError(
        source, tls.cert_file().empty() ? "tls.cert_file" : "tls.key_file",
        "TLS needs both cert_file and key_file (PEM)");
  }
  out->cert_file = tls.cert_file();
  out->key_file = tls.key_file();
  out->client_ca_file = tls.client_ca_file();
  out->require_client_cert = tls.require_client_cert();
  absl::StatusOr<std::string> cert =
      ReadPem(source, "tls.cert_file", out->cert_file);
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key =
      ReadPem(source, "tls.key_file", out->key_file);
  if (!key.ok()) return key.status();
  std::unique_ptr<X509, X509Free> x509;
  if (absl::Status s = CheckCertificate(source, "tls.cert_file", out->cert_file,
                                        *cert, &x509);
      !s.ok()) {
    return s;
  }
  Bio key_bio = MemoryBio(*key);
  std::unique_ptr<EVP_PKEY, KeyFree> pkey(
      PEM_read_bio_PrivateKey(key_bio.get(), nullptr, nullptr, nullptr));
  if (pkey == nullptr) {
    return ConfigError(source, "tls.key_file",
                       absl::StrCat("\"", out->key_file,
                                    "\" holds no unencrypted PEM private "
                                    "key (",
                                    OpenSslError(), ")"));
  }
  if (X509_check_private_key(x509.get(), pkey.get()) != 1) {
    ERR_clear_error();
    return ConfigError(
        source, "tls.key_file",
        absl::StrCat("the key in \"", out->key_file,
                     "\" does not belong to the certificate in \"",
                     out->cert_file, "\""));
  }
  out->cert_pem = *std::move(cert);
  out->key_pem = *std::move(key);
  if (out->require_client_cert && out->client_ca_file.empty()) {
    return ConfigError(source, "tls.require_client_cert",
                       "requiring client certificates needs "
                       "tls.client_ca_file to check them against");
  }
  if (!out->client_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadPem(source, "tls.client_ca_file", out->client_ca_file);
    if (!ca.ok()) return ca.status();
    if (absl::Status s = CheckCertificate(source, "tls.client_ca_file",
                                          out->client_ca_file, *ca, nullptr);
        !s.ok()) {
      return s;
    }
    out->client_ca_pem = *std::move(ca);
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ResolveSecuritySettings(const config::v1::ServerConfig& config,
                                     absl::string_view source,
                                     ServerSettings* settings) {
  if (config.has_tls()) {
    TlsSettings tls;
    if (absl::Status s = ResolveTls(config.tls(), source, &tls); !s.ok()) {
      return s;
    }
    settings->tls = std::move(tls);
  }
  if (config.has_auth()) {
    if (config.auth().tokens_file().empty()) {
      return ConfigError(source, "auth.tokens_file",
                         "authentication needs a tokens file (or leave "
                         "auth out to turn it off)");
    }
    settings->tokens_file = config.auth().tokens_file();
  }
  if (config.audit().max_file_bytes() != 0) {
    settings->audit_max_file_bytes = config.audit().max_file_bytes();
  }
  if (config.audit().files_kept() != 0) {
    settings->audit_files_kept = config.audit().files_kept();
  }
  if (config.has_metrics()) {
    settings->metrics_listen_address = config.metrics().listen_address().empty()
                                           ? "127.0.0.1:9464"
                                           : config.metrics().listen_address();
  }
  AuditLog::Options audit;
  audit.path = "audit.log";
  audit.max_file_bytes = settings->audit_max_file_bytes;
  audit.files_kept = settings->audit_files_kept;
  if (std::string why; !audit.IsValid(&why)) {
    return ConfigError(source, why.substr(0, why.find(' ')), why);
  }
  settings->allow_plaintext_non_loopback =
      config.allow_plaintext_non_loopback();
  if (!settings->tls && !IsLoopbackAddress(settings->listen_address) &&
      !settings->allow_plaintext_non_loopback) {
    return ConfigError(
        source, "listen_address",
        absl::StrCat("\"", settings->listen_address,
                     "\" is not a loopback address: plaintext gRPC there lets "
                     "anyone on the network read the traffic and move the "
                     "robot; configure tls, listen on 127.0.0.1, or set "
                     "allow_plaintext_non_loopback: true behind a firewall "
                     "(docs/security.md)"));
  }
  return absl::OkStatus();
}

}  // namespace d2delta::runtime
