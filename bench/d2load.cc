// d2load: load and soak test of d2deltad (docs/dev/performance.md, Soak).
//
//   d2load [--server build/bin/d2deltad] [--clients 8] [--watchers 4]
//          [--seconds 10] [--max-calls N] [--max-rss-growth-mb 16]
//          [--gate-lateness]
//
// Starts d2deltad on the simulated backend (loopback, a temporary state
// directory, /metrics on), then for the given time (or until --max-calls)
// drives it with:
//   - `clients` threads, each with its own connection, calling a mix of
//     reads and computations (FK, IK, reachability, batch IK, planning, robot
//     info, one-message state reads) back to back;
//   - `watchers` state streams at 100 Hz, read all the time;
//   - one operator that holds the lease and moves the robot back and forth.
// Meanwhile it samples the server's resident memory twice a second, and a
// bare SCHED_FIFO loop in this process measures what wake-up lateness the
// machine gives a 1 kHz loop under the same load: the server's control
// loop is compared with it.
//
// Reports throughput, latency percentiles per call, errors by code, stream
// and motion counts, server memory (after warm-up, peak, end), and the
// control loop's lateness against the bare loop's. Exit 1 on any error, a
// dropped stream, a failed motion, or memory growth beyond the limit; with
// --gate-lateness also when the server's p99 lateness exceeds 1.5x the bare
// loop's (+20 us, for timer granularity).

#include <httplib.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "bare_loop.h"
#include "d2delta/client/client.h"
#include "d2delta/core/loop_timing.h"

namespace {

namespace v1 = d2delta::v1;
using d2delta::client::Client;
using d2delta::client::ClientOptions;

int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// --- the server under test ------------------------------------------------

struct ServerProcess {
  pid_t pid = -1;
  std::string target;
  std::string metrics;  // host:port
  std::string log_path;
};

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool StartServer(const std::string& binary, const std::string& dir,
                 ServerProcess* out) {
  out->log_path = dir + "/server.log";
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) return false;
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(pipe_fd[1], STDOUT_FILENO);
    FILE* log = std::fopen(out->log_path.c_str(), "w");
    if (log != nullptr) dup2(fileno(log), STDERR_FILENO);
    close(pipe_fd[0]);
    const std::string state = dir + "/state";
    execl(binary.c_str(), binary.c_str(), "--listen", "127.0.0.1:0",
          "--state-dir", state.c_str(), "--metrics", "127.0.0.1:0",
          "--log-level", "info", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(pipe_fd[1]);
  out->pid = pid;
  std::string line;
  char c;
  while (read(pipe_fd[0], &c, 1) == 1 && c != '\n') line.push_back(c);
  close(pipe_fd[0]);
  const size_t at = line.rfind(' ');
  if (line.find("listening on") == std::string::npos || at == line.npos) {
    std::fprintf(stderr, "d2load: the server did not start: %s\n%s\n",
                 line.c_str(), ReadFile(out->log_path).c_str());
    return false;
  }
  out->target = line.substr(at + 1);
  std::smatch m;
  const std::string log = ReadFile(out->log_path);
  if (!std::regex_search(log, m, std::regex("metrics=([0-9.:]+)"))) {
    std::fprintf(stderr, "d2load: no metrics address in the log\n");
    return false;
  }
  out->metrics = m[1];
  return true;
}

long RssKb(pid_t pid) {
  std::ifstream in(absl::StrCat("/proc/", pid, "/status"));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// One sample's value from the /metrics page, or NaN.
double Metric(const std::string& page, const std::string& key) {
  std::istringstream in(page);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + " ", 0) == 0) {
      return std::stod(line.substr(key.size() + 1));
    }
  }
  return std::nan("");
}

std::string Scrape(const std::string& address) {
  const size_t colon = address.rfind(':');
  httplib::Client http(address.substr(0, colon),
                       std::stoi(address.substr(colon + 1)));
  auto r = http.Get("/metrics");
  return r && r->status == 200 ? r->body : "";
}

// --- load -------------------------------------------------------------------

struct OpStats {
  std::vector<double> latency_us;
  std::map<std::string, uint64_t> errors;  // by code
};

struct Totals {
  std::mutex mu;
  std::map<std::string, OpStats> ops;
  void Merge(const std::map<std::string, OpStats>& mine) {
    std::lock_guard<std::mutex> lock(mu);
    for (const auto& [name, s] : mine) {
      OpStats& t = ops[name];
      t.latency_us.insert(t.latency_us.end(), s.latency_us.begin(),
                          s.latency_us.end());
      for (const auto& [code, n] : s.errors) t.errors[code] += n;
    }
  }
};

template <typename F>
void Timed(std::map<std::string, OpStats>* stats, const char* name, F call) {
  const int64_t t0 = SteadyNs();
  const absl::Status s = call();
  OpStats& o = (*stats)[name];
  o.latency_us.push_back(static_cast<double>(SteadyNs() - t0) * 1e-3);
  if (!s.ok()) ++o.errors[absl::StatusCodeToString(s.code())];
}

void ClientThread(const std::string& target, uint64_t seed,
                  const std::atomic<bool>* running,
                  std::atomic<int64_t>* budget, std::atomic<int64_t>* done,
                  Totals* totals) {
  ClientOptions options;
  options.target = target;
  options.timeout = absl::Seconds(10);
  Client c(options);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::map<std::string, OpStats> stats;
  v1::BatchInverseKinematicsRequest batch;
  for (int i = 0; i < 100; ++i) {
    batch.add_x_mm(-20.0 + 0.4 * i);
    batch.add_y_mm(-160.0);
  }
  while (running->load() && budget->fetch_sub(1) > 0) {
    const double r = u(rng);
    if (r < 0.35) {
      Timed(&stats, "ForwardKinematics", [&] {
        return c.Fk(u(rng) * 0.6 - 0.3, u(rng) * 0.6 - 0.3).status();
      });
    } else if (r < 0.55) {
      Timed(&stats, "InverseKinematics", [&] {
        return c.Ik(u(rng) * 40 - 20, -140 - u(rng) * 30).status();
      });
    } else if (r < 0.65) {
      Timed(&stats, "CheckReachability", [&] {
        v1::CheckReachabilityRequest q;
        q.mutable_tool()->set_x_mm(u(rng) * 100 - 50);
        q.mutable_tool()->set_y_mm(-100 - u(rng) * 100);
        return c.CheckReachability(q).status();
      });
    } else if (r < 0.72) {
      Timed(&stats, "BatchInverseKinematics(100)",
            [&] { return c.BatchInverseKinematics(batch).status(); });
    } else if (r < 0.80) {
      Timed(&stats, "PlanMotion", [&] {
        v1::PlanMotionRequest p;
        *p.mutable_linear() = d2delta::client::LineTo(u(rng) * 20, -160);
        return c.PlanMotion(p).status();
      });
    } else if (r < 0.90) {
      Timed(&stats, "GetRobotInfo", [&] { return c.GetRobotInfo().status(); });
    } else {
      Timed(&stats, "StreamState(1 message)", [&] {
        v1::StreamStateRequest q;
        q.mutable_interval()->set_nanos(1'000'000);
        std::unique_ptr<d2delta::client::StateStream> s = c.StreamState(q);
        v1::RobotState state;
        const bool got = s->Read(&state);
        s->Cancel();
        const absl::Status end = s->Finish();
        return got ? absl::OkStatus() : end;
      });
    }
    done->fetch_add(1, std::memory_order_relaxed);
  }
  totals->Merge(stats);
}

struct WatchResult {
  std::atomic<uint64_t> messages{0};  // read by main() while it runs
  bool dropped = false;
  std::string why;
};

void Watcher(const std::string& target, const std::atomic<bool>* running,
             WatchResult* out) {
  ClientOptions options;
  options.target = target;
  Client c(options);
  v1::StreamStateRequest q;
  q.mutable_interval()->set_nanos(10'000'000);  // 100 Hz
  std::unique_ptr<d2delta::client::StateStream> s = c.StreamState(q);
  v1::RobotState state;
  while (running->load()) {
    if (!s->Read(&state)) {
      out->dropped = true;
      out->why = s->Finish().ToString();
      return;
    }
    out->messages.fetch_add(1, std::memory_order_relaxed);
  }
  s->Cancel();
  (void)s->Finish();
}

struct MoverResult {
  std::atomic<uint64_t> motions{0};  // read by main() while it runs
  uint64_t failures = 0;
  std::string first_failure;
};

void Mover(const std::string& target, const std::atomic<bool>* running,
           MoverResult* out) {
  ClientOptions options;
  options.target = target;
  Client c(options);
  auto fail = [out](const absl::Status& s) {
    if (out->failures++ == 0) out->first_failure = s.ToString();
  };
  absl::StatusOr<std::unique_ptr<d2delta::client::Lease>> lease =
      c.TakeLease("d2load");
  if (!lease.ok()) return fail(lease.status());
  if (absl::Status s = c.Enable().status(); !s.ok()) return fail(s);
  bool there = false;
  while (running->load()) {
    absl::StatusOr<v1::MotionStatus> m =
        c.Move(there ? d2delta::client::LineTo(0, -150)
                     : d2delta::client::LineTo(20, -170));
    if (!m.ok()) {
      fail(m.status());
      break;
    }
    out->motions.fetch_add(1, std::memory_order_relaxed);
    there = !there;
  }
}

double Percentile(std::vector<double>* v, double p) {
  if (v->empty()) return 0.0;
  std::sort(v->begin(), v->end());
  const size_t i = std::min(
      v->size() - 1, static_cast<size_t>(p * static_cast<double>(v->size())));
  return (*v)[i];
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"d2load: load and soak test of d2deltad"};
  std::string binary = "build/bin/d2deltad";
  int clients = 8, watchers = 4;
  double seconds = 10.0, max_growth_mb = 16.0;
  int64_t max_calls = std::numeric_limits<int64_t>::max();
  bool gate_lateness = false;
  app.add_option("--server", binary, "the d2deltad binary to start");
  app.add_option("--clients", clients, "client threads making calls");
  app.add_option("--watchers", watchers, "state streams at 100 Hz");
  app.add_option("--seconds", seconds, "how long to run");
  app.add_option("--max-calls", max_calls, "stop after this many calls");
  app.add_option("--max-rss-growth-mb", max_growth_mb,
                 "fail if server memory grows more than this after warm-up");
  app.add_flag("--gate-lateness", gate_lateness,
               "fail if the control loop's p99 lateness exceeds 1.5x the "
               "bare loop's");
  CLI11_PARSE(app, argc, argv);
  signal(SIGPIPE, SIG_IGN);

  const std::string dir = (std::filesystem::temp_directory_path() /
                           absl::StrCat("d2load-", getpid()))
                              .string();
  std::filesystem::create_directories(dir);
  ServerProcess server;
  if (!StartServer(binary, dir, &server)) return 2;
  std::printf(
      "d2load: server %s (pid %d), metrics %s; %d clients, %d "
      "watchers, 1 mover, %.0f s\n",
      server.target.c_str(), server.pid, server.metrics.c_str(), clients,
      watchers, seconds);

  std::atomic<bool> running{true};
  std::atomic<int64_t> budget{max_calls};
  Totals totals;
  std::vector<std::thread> threads;
  std::vector<WatchResult> watched(static_cast<size_t>(watchers));
  std::vector<std::atomic<int64_t>> client_calls(static_cast<size_t>(clients));
  MoverResult moved;
  // The controller's loop minus its work, at its priority, under the load.
  d2delta::bench::BareLoop bare(1'000'000, 50);
  bare.Start();
  const int64_t t0 = SteadyNs();
  for (int i = 0; i < clients; ++i) {
    threads.emplace_back(ClientThread, server.target, 1000 + i, &running,
                         &budget, &client_calls[static_cast<size_t>(i)],
                         &totals);
  }
  for (int i = 0; i < watchers; ++i) {
    threads.emplace_back(Watcher, server.target, &running,
                         &watched[static_cast<size_t>(i)]);
  }
  threads.emplace_back(Mover, server.target, &running, &moved);

  // Memory: the baseline is the first sample once every part of the load
  // has done some work (connections, caches, pools and streams set up),
  // counted in work, not in seconds, so that a loaded machine's slower
  // warm-up does not look like growth: each client 200 calls (less with a
  // small --max-calls: half its share), each watcher 20 messages, the mover
  // both ways twice. "Flat" is measured from there.
  const int64_t warm_calls =
      std::min<int64_t>(200, max_calls / std::max(1, clients) / 2);
  auto warmed_up = [&] {
    for (const std::atomic<int64_t>& n : client_calls) {
      if (n.load(std::memory_order_relaxed) < warm_calls) return false;
    }
    for (const WatchResult& w : watched) {
      if (w.messages.load(std::memory_order_relaxed) < 20) return false;
    }
    return moved.motions.load(std::memory_order_relaxed) >= 4;
  };
  long rss_base = -1, rss_peak = 0, rss_last = 0;
  double warm_s = -1.0;
  while (running.load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const double t = static_cast<double>(SteadyNs() - t0) * 1e-9;
    rss_last = RssKb(server.pid);
    rss_peak = std::max(rss_peak, rss_last);
    if (rss_base < 0 && warmed_up()) {
      rss_base = rss_last;
      warm_s = t;
    }
    if (t >= seconds || budget.load() <= 0) running.store(false);
  }
  const double elapsed = static_cast<double>(SteadyNs() - t0) * 1e-9;
  for (std::thread& t : threads) t.join();
  bare.Stop();
  const std::string page = Scrape(server.metrics);
  kill(server.pid, SIGTERM);
  int status = 0;
  waitpid(server.pid, &status, 0);

  // --- report
  // -----------------------------------------------------------------
  uint64_t calls = 0, errors = 0;
  std::printf("\n%-30s %9s %9s %9s %9s %9s  errors\n", "call", "count", "per s",
              "p50 us", "p99 us", "p99.9 us");
  for (auto& [name, s] : totals.ops) {
    uint64_t e = 0;
    std::string codes;
    for (const auto& [code, n] : s.errors) {
      e += n;
      codes += absl::StrCat(" ", code, "=", n);
    }
    calls += s.latency_us.size();
    errors += e;
    std::printf("%-30s %9zu %9.0f %9.0f %9.0f %9.0f  %llu%s\n", name.c_str(),
                s.latency_us.size(),
                static_cast<double>(s.latency_us.size()) / elapsed,
                Percentile(&s.latency_us, 0.5), Percentile(&s.latency_us, 0.99),
                Percentile(&s.latency_us, 0.999),
                static_cast<unsigned long long>(e), codes.c_str());
  }
  uint64_t messages = 0, dropped = 0;
  for (const WatchResult& w : watched) {
    messages += w.messages.load();
    if (w.dropped) {
      ++dropped;
      std::printf("watcher dropped: %s\n", w.why.c_str());
    }
  }
  const d2delta::core::LoopTiming b = bare.Summary();
  const double server_p99_us =
      Metric(page, "d2delta_control_loop_lateness_seconds{quantile=\"0.99\"}") *
      1e6;
  const double server_max_us =
      Metric(page, "d2delta_control_loop_lateness_seconds{quantile=\"1\"}") *
      1e6;
  const double server_late =
      Metric(page, "d2delta_control_loop_late_cycles_total");
  const double server_cycles =
      Metric(page, "d2delta_control_loop_cycles_total");
  const double ratio = server_p99_us / std::max(b.p99_lateness_us, 1.0);
  char base_text[64] = "never warmed up (the run ended first)";
  char growth_text[32] = "growth unknown";
  if (rss_base >= 0) {
    std::snprintf(base_text, sizeof(base_text),
                  "%.1f MB after warm-up (%.1f s)",
                  static_cast<double>(rss_base) / 1024.0, warm_s);
    std::snprintf(growth_text, sizeof(growth_text), "growth %.1f MB",
                  static_cast<double>(rss_last - rss_base) / 1024.0);
  }
  std::printf(
      "\ncalls: %llu in %.1f s = %.0f /s, errors %llu\n"
      "state streams: %d at 100 Hz, %llu messages (%.0f /s), dropped %llu\n"
      "motions: %llu, failed %llu%s%s\n"
      "server memory (RSS): %s, peak %.1f MB, end %.1f MB (%s, limit %.0f "
      "MB)\n"
      "control loop: p99 lateness %.1f us, max %.1f us, late cycles %.0f of "
      "%.0f\n"
      "bare loop (%s, same load): p99 %.1f us, max %.1f us, late %llu of "
      "%llu\n"
      "lateness ratio p99 server / bare: %.2f (target <= 1.5)\n",
      static_cast<unsigned long long>(calls), elapsed,
      static_cast<double>(calls) / elapsed,
      static_cast<unsigned long long>(errors), watchers,
      static_cast<unsigned long long>(messages),
      static_cast<double>(messages) / elapsed,
      static_cast<unsigned long long>(dropped),
      static_cast<unsigned long long>(moved.motions.load()),
      static_cast<unsigned long long>(moved.failures),
      moved.failures ? ": " : "", moved.first_failure.c_str(), base_text,
      static_cast<double>(rss_peak) / 1024.0,
      static_cast<double>(rss_last) / 1024.0, growth_text, max_growth_mb,
      server_p99_us, server_max_us, server_late, server_cycles,
      bare.scheduler().c_str(), b.p99_lateness_us, b.max_lateness_us,
      static_cast<unsigned long long>(b.late_cycles),
      static_cast<unsigned long long>(b.cycles), ratio);
  bool ok = true;
  auto check = [&ok](bool pass, const char* what) {
    std::printf("%s %s\n", pass ? "PASS" : "FAIL", what);
    ok = ok && pass;
  };
  check(errors == 0, "no call failed");
  check(dropped == 0, "no state stream was dropped");
  check(moved.failures == 0 && moved.motions.load() > 0,
        "every motion succeeded");
  // Without a baseline there is nothing to compare: the run ended before
  // the warm-up's work was done (too short for this machine).
  check(rss_base >= 0 &&
            static_cast<double>(rss_last - rss_base) / 1024.0 <= max_growth_mb,
        rss_base >= 0 ? "server memory flat after warm-up"
                      : "server memory flat after warm-up (never warmed up: "
                        "run longer)");
  check(WIFEXITED(status) && WEXITSTATUS(status) == 0,
        "the server exited cleanly on SIGTERM");
  const bool lateness_ok = server_p99_us <= 1.5 * b.p99_lateness_us + 20.0;
  if (gate_lateness) {
    check(lateness_ok, "control-loop p99 lateness within 1.5x the bare loop");
  } else {
    std::printf(
        "%s control-loop p99 lateness within 1.5x the bare loop "
        "(reported, not gated)\n",
        lateness_ok ? "pass" : "miss");
  }
  std::filesystem::remove_all(dir);
  return ok ? 0 : 1;
}
