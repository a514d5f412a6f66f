// Control-loop timing soak (issue 4): the real server's 1 kHz controller
// loop beside a bare SCHED_FIFO loop measured in the same process and run.
//
// Three phases of --seconds each (default 60), one after the other:
//  1. bare:   a thread at SCHED_FIFO (the controller's priority) that only
//             sleeps to absolute 1 kHz deadlines and measures its wake-up
//             lateness exactly as Controller::ThreadMain does;
//  2. idle:   a fresh in-process server (default ServerSettings, loopback
//             port 0, temporary state directory), controller enabled and
//             holding, no clients;
//  3. loaded: a fresh server as in 2, with 16 client threads streaming state
//             at 1 kHz (StreamState, interval 1 ms) and 16 client threads
//             calling unary InverseKinematics back to back, each on its own
//             channel (own TCP connection).
// A fresh server per phase because the controller's lateness histogram is
// cumulative and cannot be reset from outside the core: cycles and late
// cycles are differences over the measured window; p50/p99/max come from the
// histogram, which also holds the server's warm-up (about 1 s before the
// window; flagged in the output).
//
// Usage: bench_loop_timing [--seconds N] [--json FILE]

#include "d2delta/core/loop_timing.h"

#include <grpcpp/grpcpp.h>
#include <pthread.h>
#include <sched.h>
#include <stdlib.h>
#include <sys/utsname.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <future>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "bare_loop.h"
#include "d2delta/core/controller.h"
#include "d2delta/server/server.h"
#include "d2delta/v1/kinematics_service.grpc.pb.h"
#include "d2delta/v1/motion_service.grpc.pb.h"

namespace d2delta {
namespace {

constexpr int kRealtimePriority = 50;  // ControllerOptions' default
constexpr double kCycleHz = 1000.0;
constexpr int kStreamClients = 16;
constexpr int kIkClients = 16;
constexpr double kTargetRatio = 1.5;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

void SleepSeconds(double seconds) {
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
}

struct PhaseResult {
  std::string name;
  core::LoopTiming timing;  // cycles, late_cycles over the window
  double seconds = 0.0;
  std::string scheduler;
  std::string note;
  // Load actually offered (loaded phase).
  double stream_messages_per_s = 0.0;
  double ik_calls_per_s = 0.0;
  uint64_t ik_errors = 0;
  uint64_t stream_failures = 0;
};

// --- Phase 1: the bare loop. ----------------------------------------------

PhaseResult RunBareLoop(double seconds) {
  PhaseResult r;
  r.name = "bare SCHED_FIFO loop";
  const int64_t period_ns = static_cast<int64_t>(std::llround(1e9 / kCycleHz));
  bench::BareLoop loop(period_ns, kRealtimePriority);
  loop.set_measuring(false);
  loop.Start();
  r.scheduler = loop.scheduler();
  SleepSeconds(1.0);  // warm-up, not counted
  loop.set_measuring(true);
  const int64_t t0 = SteadyNowNs();
  SleepSeconds(seconds);
  loop.set_measuring(false);
  r.seconds = static_cast<double>(SteadyNowNs() - t0) * 1e-9;
  loop.Stop();
  r.timing = loop.Summary();
  r.note = "1 s warm-up excluded";
  return r;
}

// --- Phases 2 and 3: the real server. --------------------------------------

std::shared_ptr<grpc::Channel> OwnChannel(const std::string& address) {
  grpc::ChannelArguments args;
  // A channel of its own: no subchannel (connection) shared with the others.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(),
                                   args);
}

struct Load {
  std::atomic<bool> stop{false};
  std::atomic<uint64_t> stream_messages{0};
  std::atomic<uint64_t> ik_calls{0};
  std::atomic<uint64_t> ik_errors{0};
  std::atomic<uint64_t> stream_failures{0};
  std::atomic<int> streams_started{0};
  std::atomic<int> ik_started{0};
  std::vector<std::thread> threads;

  void Start(const std::string& address) {
    for (int i = 0; i < kStreamClients; ++i) {
      threads.emplace_back([this, address] { StreamClient(address); });
    }
    for (int i = 0; i < kIkClients; ++i) {
      threads.emplace_back([this, address, i] { IkClient(address, i); });
    }
  }
  void StopAndJoin() {
    stop.store(true);
    for (std::thread& t : threads) t.join();
    threads.clear();
  }

  void StreamClient(const std::string& address) {
    auto stub = v1::MotionService::NewStub(OwnChannel(address));
    grpc::ClientContext ctx;
    v1::StreamStateRequest request;
    request.mutable_interval()->set_nanos(1'000'000);  // 1 kHz
    auto reader = stub->StreamState(&ctx, request);
    v1::StreamStateResponse response;
    bool first = true, cancelled = false;
    while (reader->Read(&response)) {
      if (first) {
        streams_started.fetch_add(1);
        first = false;
      }
      stream_messages.fetch_add(1, std::memory_order_relaxed);
      if (!cancelled && stop.load(std::memory_order_relaxed)) {
        ctx.TryCancel();
        cancelled = true;
      }
    }
    const grpc::Status s = reader->Finish();
    if (!cancelled || first) {
      stream_failures.fetch_add(1);
      std::fprintf(stderr, "state stream ended early: %s\n",
                   s.error_message().c_str());
    }
  }

  void IkClient(const std::string& address, int index) {
    auto stub = v1::KinematicsService::NewStub(OwnChannel(address));
    v1::InverseKinematicsRequest request;
    v1::InverseKinematicsResponse response;
    bool first = true;
    // Points on circles around (0, -155), inside the workspace.
    double angle_rad = 0.37 * index;
    const double radius_mm = 5.0 + static_cast<double>(index);
    while (!stop.load(std::memory_order_relaxed)) {
      grpc::ClientContext ctx;
      ctx.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
      request.mutable_tool()->set_x_mm(radius_mm * std::cos(angle_rad));
      request.mutable_tool()->set_y_mm(-155.0 +
                                       radius_mm * std::sin(angle_rad));
      angle_rad += 0.01;
      const grpc::Status s = stub->InverseKinematics(&ctx, request, &response);
      if (s.ok() && response.solutions_size() == 1) {
        ik_calls.fetch_add(1, std::memory_order_relaxed);
      } else {
        ik_errors.fetch_add(1, std::memory_order_relaxed);
      }
      if (first) {
        ik_started.fetch_add(1);
        first = false;
      }
    }
  }
};

PhaseResult RunServer(double seconds, bool loaded) {
  PhaseResult r;
  r.name = loaded ? "server, loaded" : "server, idle";
  char dir_template[] = "/tmp/d2delta-loop-timing-XXXXXX";
  const char* dir = mkdtemp(dir_template);
  if (dir == nullptr) {
    std::fprintf(stderr, "mkdtemp: %s\n", std::strerror(errno));
    std::exit(1);
  }
  server::ServerSettings settings;
  settings.listen_address = "127.0.0.1:0";
  settings.state_dir = dir;
  server::Logger log(server::LogLevel::kWarning);
  absl::StatusOr<std::unique_ptr<server::Server>> started =
      server::Server::Start(settings, &log);
  if (!started.ok()) {
    std::fprintf(stderr, "server: %s\n", started.status().ToString().c_str());
    std::exit(1);
  }
  std::unique_ptr<server::Server> srv = std::move(*started);
  core::Controller& controller = srv->motion().controller();
  r.scheduler = controller.realtime_report();
  // Enabled and holding: the loop reads the backend, computes and writes a
  // setpoint and publishes a snapshot every cycle.
  std::promise<absl::Status> enabled;
  srv->motion().Enable(nullptr,
                       [&enabled](absl::Status s) { enabled.set_value(s); });
  if (absl::Status s = enabled.get_future().get(); !s.ok()) {
    std::fprintf(stderr, "enable: %s\n", s.ToString().c_str());
    std::exit(1);
  }
  Load load;
  const int64_t warm_start = SteadyNowNs();
  if (loaded) {
    load.Start(srv->address());
    const int64_t give_up = SteadyNowNs() + 20'000'000'000;
    while ((load.streams_started.load() < kStreamClients ||
            load.ik_started.load() < kIkClients) &&
           SteadyNowNs() < give_up) {
      SleepSeconds(0.01);
    }
    if (load.streams_started.load() < kStreamClients ||
        load.ik_started.load() < kIkClients) {
      std::fprintf(stderr, "clients did not start: %d streams, %d IK\n",
                   load.streams_started.load(), load.ik_started.load());
      std::exit(1);
    }
  }
  // At least 1 s of warm-up (server start, connections) before the window.
  const double warm_s =
      1.0 - static_cast<double>(SteadyNowNs() - warm_start) * 1e-9;
  if (warm_s > 0.0) SleepSeconds(warm_s);
  const core::LoopTiming before = controller.loop_timing();
  const uint64_t messages0 = load.stream_messages.load();
  const uint64_t calls0 = load.ik_calls.load();
  const uint64_t errors0 = load.ik_errors.load();
  const int64_t t0 = SteadyNowNs();
  SleepSeconds(seconds);
  const core::LoopTiming after = controller.loop_timing();
  const int64_t t1 = SteadyNowNs();
  r.seconds = static_cast<double>(t1 - t0) * 1e-9;
  r.stream_messages_per_s =
      static_cast<double>(load.stream_messages.load() - messages0) / r.seconds;
  r.ik_calls_per_s =
      static_cast<double>(load.ik_calls.load() - calls0) / r.seconds;
  r.ik_errors = load.ik_errors.load() - errors0;
  if (loaded) load.StopAndJoin();
  r.stream_failures = load.stream_failures.load();
  srv->Shutdown(absl::Seconds(2));
  srv.reset();
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);

  r.timing = after;
  r.timing.cycles = after.cycles - before.cycles;
  r.timing.late_cycles = after.late_cycles - before.late_cycles;
  const uint64_t warm_cycles = before.cycles;
  r.note =
      absl::StrCat("percentiles/max include ", warm_cycles, " warm-up cycles",
                   after.max_lateness_us > before.max_lateness_us
                       ? ""
                       : " (max reached during warm-up)");
  return r;
}

// --- Report. ---------------------------------------------------------------

double LateFraction(const PhaseResult& r) {
  return r.timing.cycles == 0 ? 0.0
                              : static_cast<double>(r.timing.late_cycles) /
                                    static_cast<double>(r.timing.cycles);
}

// value / baseline; infinity when only the baseline is 0, 1 when both are.
double Ratio(double value, double baseline) {
  if (baseline > 0.0) return value / baseline;
  return value > 0.0 ? INFINITY : 1.0;
}

std::string Fmt(double v, const char* format = "%.2f") {
  if (std::isinf(v)) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

std::string ReadFirstLine(const char* path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

struct Machine {
  long cpus = 0;  // NOLINT
  bool hypervisor = false;
  std::string kernel;
  std::string rt_runtime_us, rt_period_us;
};

Machine DescribeMachine() {
  Machine m;
  m.cpus = sysconf(_SC_NPROCESSORS_ONLN);
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("flags", 0) == 0 &&
        line.find(" hypervisor") != std::string::npos) {
      m.hypervisor = true;
    }
  }
  utsname u{};
  if (uname(&u) == 0) m.kernel = absl::StrCat(u.release, " ", u.machine);
  m.rt_runtime_us = ReadFirstLine("/proc/sys/kernel/sched_rt_runtime_us");
  m.rt_period_us = ReadFirstLine("/proc/sys/kernel/sched_rt_period_us");
  return m;
}

struct Check {
  std::string label;
  double ratio;
  bool met;
};

std::vector<Check> Checks(const std::vector<PhaseResult>& phases) {
  const PhaseResult& bare = phases[0];
  std::vector<Check> checks;
  for (size_t i = 1; i < phases.size(); ++i) {
    const PhaseResult& p = phases[i];
    const double late = Ratio(LateFraction(p), LateFraction(bare));
    const double p99 =
        Ratio(p.timing.p99_lateness_us, bare.timing.p99_lateness_us);
    checks.push_back({absl::StrCat(p.name, " / bare: late cycles (per cycle)"),
                      late, late <= kTargetRatio});
    checks.push_back({absl::StrCat(p.name, " / bare: p99 lateness"), p99,
                      p99 <= kTargetRatio});
  }
  return checks;
}

void PrintReport(const Machine& m, const std::vector<PhaseResult>& phases,
                 const std::vector<Check>& checks) {
  std::printf(
      "\nmachine: %ld CPUs%s, kernel %s, RT throttling %s us per %s us\n",
      m.cpus, m.hypervisor ? " (virtual: hypervisor flag set)" : "",
      m.kernel.c_str(), m.rt_runtime_us.c_str(), m.rt_period_us.c_str());
  std::printf("1 kHz loop, lateness = wake-up - deadline, late = > 1 period\n");
  std::printf("%-22s %8s %7s %8s %10s %10s %10s\n", "phase", "seconds",
              "cycles", "late", "p50 us", "p99 us", "max us");
  for (const PhaseResult& p : phases) {
    std::printf(
        "%-22s %8.1f %7llu %8llu %10.0f %10.0f %10.1f\n", p.name.c_str(),
        p.seconds,
        static_cast<unsigned long long>(p.timing.cycles),       // NOLINT
        static_cast<unsigned long long>(p.timing.late_cycles),  // NOLINT
        p.timing.p50_lateness_us, p.timing.p99_lateness_us,
        p.timing.max_lateness_us);
  }
  std::printf("ratios (same run; target <= %.1f):\n", kTargetRatio);
  for (const Check& c : checks) {
    std::printf("  %-48s %6s  %s\n", c.label.c_str(), Fmt(c.ratio).c_str(),
                c.met ? "met" : "MISSED");
  }
  std::printf("scheduler and notes:\n");
  for (const PhaseResult& p : phases) {
    std::printf("  %-22s %s; %s\n", p.name.c_str(), p.scheduler.c_str(),
                p.note.c_str());
  }
  const PhaseResult& loaded = phases.back();
  std::printf(
      "load offered (loaded phase): %d state streams at 1 kHz -> %.0f "
      "messages/s in all; %d IK clients -> %.0f calls/s in all (%llu "
      "errors, %llu streams ended early)\n",
      kStreamClients, loaded.stream_messages_per_s, kIkClients,
      loaded.ik_calls_per_s,
      static_cast<unsigned long long>(loaded.ik_errors),         // NOLINT
      static_cast<unsigned long long>(loaded.stream_failures));  // NOLINT
}

std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string JsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  return Fmt(v, "%.6g");
}

void WriteJson(const std::string& path, const Machine& m,
               const std::vector<PhaseResult>& phases,
               const std::vector<Check>& checks) {
  std::ostringstream o;
  o << "{\n  \"machine\": {\"cpus\": " << m.cpus
    << ", \"hypervisor\": " << (m.hypervisor ? "true" : "false")
    << ", \"kernel\": " << JsonString(m.kernel)
    << ", \"sched_rt_runtime_us\": " << JsonString(m.rt_runtime_us)
    << ", \"sched_rt_period_us\": " << JsonString(m.rt_period_us) << "},\n";
  o << "  \"cycle_hz\": " << kCycleHz << ",\n  \"phases\": [\n";
  for (size_t i = 0; i < phases.size(); ++i) {
    const PhaseResult& p = phases[i];
    o << "    {\"name\": " << JsonString(p.name)
      << ", \"seconds\": " << JsonNumber(p.seconds)
      << ", \"cycles\": " << p.timing.cycles
      << ", \"late_cycles\": " << p.timing.late_cycles
      << ", \"p50_lateness_us\": " << JsonNumber(p.timing.p50_lateness_us)
      << ", \"p99_lateness_us\": " << JsonNumber(p.timing.p99_lateness_us)
      << ", \"max_lateness_us\": " << JsonNumber(p.timing.max_lateness_us)
      << ", \"scheduler\": " << JsonString(p.scheduler)
      << ", \"note\": " << JsonString(p.note)
      << ", \"stream_messages_per_s\": " << JsonNumber(p.stream_messages_per_s)
      << ", \"ik_calls_per_s\": " << JsonNumber(p.ik_calls_per_s)
      << ", \"ik_errors\": " << p.ik_errors
      << ", \"stream_failures\": " << p.stream_failures << "}"
      << (i + 1 < phases.size() ? ",\n" : "\n");
  }
  o << "  ],\n  \"target_ratio\": " << kTargetRatio << ",\n  \"checks\": [\n";
  for (size_t i = 0; i < checks.size(); ++i) {
    o << "    {\"label\": " << JsonString(checks[i].label)
      << ", \"ratio\": " << JsonNumber(checks[i].ratio)
      << ", \"met\": " << (checks[i].met ? "true" : "false") << "}"
      << (i + 1 < checks.size() ? ",\n" : "\n");
  }
  o << "  ]\n}\n";
  std::ofstream out(path);
  out << o.str();
  if (!out) std::fprintf(stderr, "could not write %s\n", path.c_str());
}

int Main(int argc, char** argv) {
  double seconds = 60.0;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    } else if (arg == "--json" && i + 1 < argc) {
      json_path = argv[++i];
    } else {
      std::fprintf(stderr, "usage: %s [--seconds N] [--json FILE]\n", argv[0]);
      return 2;
    }
  }
  if (!(seconds > 0.0)) {
    std::fprintf(stderr, "--seconds must be > 0\n");
    return 2;
  }
  const Machine machine = DescribeMachine();
  std::vector<PhaseResult> phases;
  std::printf("phase 1/3: bare SCHED_FIFO loop, %.0f s\n", seconds);
  std::fflush(stdout);
  phases.push_back(RunBareLoop(seconds));
  std::printf("phase 2/3: server idle, %.0f s\n", seconds);
  std::fflush(stdout);
  phases.push_back(RunServer(seconds, false));
  std::printf(
      "phase 3/3: server with %d state streams and %d IK clients, "
      "%.0f s\n",
      kStreamClients, kIkClients, seconds);
  std::fflush(stdout);
  phases.push_back(RunServer(seconds, true));
  const std::vector<Check> checks = Checks(phases);
  PrintReport(machine, phases, checks);
  if (!json_path.empty()) WriteJson(json_path, machine, phases, checks);
  return 0;
}

}  // namespace
}  // namespace d2delta

int main(int argc, char** argv) { return d2delta::Main(argc, argv); }
