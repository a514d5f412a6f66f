// d2deltad: the d2delta motion-control server.
//
//   d2deltad [--config FILE] [--listen ADDR] [--state-dir DIR]
//            [--log-level LEVEL] [--backend NAME] [--metrics ADDR]
//            [--http-listen ADDR] [--web-root DIR]
//
// Prints "d2deltad listening on HOST:PORT" on stdout once it serves (with
// --listen 127.0.0.1:0 the port is the one the kernel chose), and with HTTP
// on "d2deltad http listening on http://HOST:PORT/". SIGINT/SIGTERM:
// health goes NOT_SERVING, calls in flight get 2 s, then the server exits.
// SIGHUP: the tokens file is read again (docs/security.md).

#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <thread>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "d2delta/server/runtime_names.h"
#include "d2delta/server/server.h"
#include "version.h"

namespace {

// The HMI next to an installed binary (PREFIX/bin -> PREFIX/share/d2delta/
// web), else the build tree's; "" when neither exists.
std::string DefaultWebRoot() {
  std::error_code error;
  const std::filesystem::path exe =
      std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path installed =
        exe.parent_path().parent_path() / "share" / "d2delta" / "web";
    if (std::filesystem::is_directory(installed, error)) {
      return installed.string();
    }
  }
  if (std::filesystem::is_directory(D2DELTA_BUILD_WEB_ROOT, error)) {
    return D2DELTA_BUILD_WEB_ROOT;
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace d2delta::server;  // NOLINT: the binary's entry point.
  CLI::App app{"d2deltad: D2 robot motion-control server (gRPC)"};
  std::string config_path;
  std::string listen, state_dir, log_level, backend;
  app.add_option("--config", config_path, "YAML configuration file");
  app.add_option("--listen", listen, "host:port to listen on (port 0: any)");
  app.add_option("--state-dir", state_dir, "directory for the server's data");
  app.add_option("--log-level", log_level, "debug, info, warning or error");
  app.add_option("--backend", backend, "hardware backend (sim)");
  std::string metrics;
  app.add_option("--metrics", metrics,
                 "serve GET /metrics on host:port (port 0: any free)");
  std::string http_listen, web_root;
  app.add_option("--http-listen", http_listen,
                 "serve HTTP/JSON (Connect) and the HMI on host:port (port 0: "
                 "any free)");
  app.add_option("--web-root", web_root,
                 "directory of the HMI's files (default: the installed or "
                 "built ones)");
  app.set_version_flag("--version", kVersion);
  CLI11_PARSE(app, argc, argv);

  // Block the stop signals in every thread; one thread waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Logger log;
  d2delta::config::v1::ServerConfig config;
  const std::string source = config_path.empty() ? "(defaults)" : config_path;
  if (!config_path.empty()) {
    absl::StatusOr<d2delta::config::v1::ServerConfig> loaded =
        LoadConfigFile(config_path);
    if (!loaded.ok()) {
      std::fprintf(stderr, "d2deltad: %s\n",
                   std::string(loaded.status().message()).c_str());
      return 2;
    }
    config = *loaded;
  }
  ConfigOverrides overrides;
  if (!listen.empty()) overrides.listen_address = listen;
  if (!state_dir.empty()) overrides.state_dir = state_dir;
  if (!log_level.empty()) overrides.log_level = log_level;
  if (!backend.empty()) overrides.backend = backend;
  if (!metrics.empty()) overrides.metrics_listen_address = metrics;
  if (!http_listen.empty()) overrides.http_listen_address = http_listen;
  if (!web_root.empty()) overrides.web_root = web_root;
  absl::StatusOr<ServerSettings> settings =
      ResolveSettings(config, overrides, source);
  if (!settings.ok()) {
    std::fprintf(stderr, "d2deltad: %s\n",
                 std::string(settings.status().message()).c_str());
    return 2;
  }
  log.set_level(settings->log_level);
  if (settings->http.web_root.empty()) {
    settings->http.web_root = DefaultWebRoot();
  }

  absl::StatusOr<std::unique_ptr<Server>> server =
      Server::Start(*settings, &log);
  if (!server.ok()) {
    std::fprintf(stderr, "d2deltad: %s\n",
                 std::string(server.status().message()).c_str());
    return 1;
  }
  log.Info(
      "start",
      absl::StrCat(
          "version=", kVersion, " address=", (*server)->address(),
          " backend=", settings->backend, " state_dir=", settings->state_dir,
          " geometry=\"", settings->geometry.DebugString(),
          "\" geometry_source=", settings->geometry_source, " tls=",
          !settings->tls                         ? "off"
          : settings->tls->require_client_cert   ? "mutual"
          : settings->tls->client_ca_pem.empty() ? "on"
                                                 : "on,client-cert-optional",
          " auth=", (*server)->auth_enabled() ? settings->tokens_file : "off",
          " metrics=",
          (*server)->metrics_address().empty() ? std::string("off")
                                               : (*server)->metrics_address(),
          " http=",
          (*server)->http_url().empty() ? std::string("off")
                                        : (*server)->http_url(),
          " web_root=",
          settings->http.web_root.empty() ? "(none)"
                                          : settings->http.web_root));
  std::printf("d2deltad listening on %s\n", (*server)->address().c_str());
  if (!(*server)->http_url().empty()) {
    std::printf("d2deltad http listening on %s\n",
                (*server)->http_url().c_str());
  }
  std::fflush(stdout);

  std::thread stopper([&] {
    int sig = 0;
    for (;;) {
      sigwait(&signals, &sig);
      if (sig != SIGHUP) break;
      const absl::Status reloaded = (*server)->ReloadTokens();
      if (reloaded.ok()) {
        log.Info("tokens", absl::StrCat("reloaded ", settings->tokens_file));
      } else {
        log.Error("tokens",
                  absl::StrCat("reload failed, the previous tokens stay in "
                               "force: ",
                               reloaded.message()));
      }
    }
    log.Info("stop", absl::StrCat("signal=", sig, " grace_ms=2000"));
    (*server)->Shutdown(absl::Seconds(2));
  });
  (*server)->Wait();
  stopper.join();
  log.Info("stopped");
  return 0;
}
