#ifndef D2DELTA_CLIENT_CPP_SRC_D2CTL_TOKEN_H_
#define D2DELTA_CLIENT_CPP_SRC_D2CTL_TOKEN_H_

// Internal to d2ctl: `token new NAME ROLE` makes a bearer token and prints
// it with its tokens-file entry (docs/security.md). Offline: no server.

#include <string>

#include "CLI/CLI.hpp"

namespace d2delta::client::cli {

struct TokenArgs {
  std::string name;
  std::string role;
};

/// Adds `token new`; returns the `token` subcommand.
CLI::App* AddTokenCommand(CLI::App& app, TokenArgs& a);

/// Prints a new token (once: only its hash is kept anywhere) and the entry
/// for the server's tokens file. @return the exit status.
int RunTokenCommand(const TokenArgs& a);

}  // namespace d2delta::client::cli

#endif  // D2DELTA_CLIENT_CPP_SRC_D2CTL_TOKEN_H_
