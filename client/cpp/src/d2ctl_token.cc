#include "d2ctl_token.h"

#include <openssl/rand.h>

#include <cstdio>

#include "d2delta/util/sha256.h"

namespace d2delta::client::cli {
CLI::App* AddTokenCommand(CLI::App& app, TokenArgs& a) {
  CLI::App* token = app.add_subcommand(
      "token", "bearer tokens for the server's tokens file (offline)");
  token->require_subcommand(1);
  CLI::App* make = token->add_subcommand(
      "new", "print a new random token and its tokens-file entry");
  make->add_option("name", a.name, "who the caller is (in logs)")->required();
  make->add_option("role", a.role, "observer, operator or admin")
      ->required()
      ->check(CLI::IsMember({"observer", "operator", "admin"}));
  return token;
}

int RunTokenCommand(const TokenArgs& a) {
  // 32 bytes from the OS's CSPRNG: 256 bits, printed as hex.
  unsigned char secret[32];
  if (RAND_bytes(secret, sizeof(secret)) != 1) {
    std::fprintf(stderr, "d2ctl: no random bytes from OpenSSL\n");
    return 1;
  }
  const std::string token =
      "d2d_" + util::HexLower(absl::string_view(
                   reinterpret_cast<const char*>(secret), sizeof(secret)));
  std::printf(
      "token (give it to %s; it is shown only now):\n  %s\n"
      "entry for the server's tokens file (then SIGHUP d2deltad):\n"
      "  - name: %s\n    role: %s\n    sha256: %s\n",
      a.name.c_str(), token.c_str(), a.name.c_str(), a.role.c_str(),
      util::Sha256Hex(token).c_str());
  return 0;
}

}  // namespace d2delta::client::cli
