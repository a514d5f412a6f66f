// Bus cycle time of the Modbus backend on loopback Modbus TCP, two fake
// drives in this process (docs/dev/performance.md, "Modbus bus cycle"; ratios
// by scripts/bench.sh through bench/report_ratios.py):
//  - BM_ModbusRoundTrip, the baseline: one raw libmodbus transaction (read
//    the statusword, one register) against a fake drive, per iteration: the
//    floor cost of a Modbus TCP request/response here.
//  - BM_ModbusBusCycle/HZ: the backend (NewModbusBackend) at bus_cycle_hz =
//    HZ, enabled, fed a setpoint every millisecond as the control loop
//    would. One iteration is one bus cycle of the I/O thread (every read
//    and write of both drives); its time (manual time) is that cycle's bus
//    I/O, so the time per item is the cost of a cycle and
//    cycle / round trip says how many raw transactions a cycle costs.
//    Counters: the achieved period (start to start) against the configured
//    one and its jitter, the I/O time per cycle, transactions per cycle,
//    the backend's own GetBusDiagnostics figures, bus errors.
//
// How cycles are seen: this executable is linked with --wrap for the three
// libmodbus request functions the backend uses (bench/CMakeLists.txt), so
// every request is timestamped (start, end) as it is made, without changing
// the library. A cycle starts with theta1's statusword read (io_cycle.cc:
// each cycle reads theta1 then theta4, then writes both); its I/O ends with
// the last request before the next cycle's first. The wrapper costs two
// steady_clock reads per request, the same in the baseline (it goes through
// it too).
//
// Every benchmark run starts two fresh fake drives (each serves one TCP
// client and integrates its dynamics on its own thread every 0.5 ms), the
// baseline too, so the background load is the same.

#include <benchmark/benchmark.h>
#include <modbus/modbus.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "d2delta/core/backend.h"
#include "d2delta/core/clock.h"
#include "d2delta/modbus/fake_drive.h"
#include "d2delta/modbus/modbus_backend.h"
#include "d2delta/modbus/register_map.h"

namespace d2delta::modbus {
namespace {

using SteadyTime = std::chrono::steady_clock;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             SteadyTime::now().time_since_epoch())
      .count();
}

constexpr int kTheta1Unit = 1;
constexpr int kTheta4Unit = 2;

// ---------------------------------------------------------------------------
// Every libmodbus request, timestamped (filled by the --wrap functions below).

struct BusEvent {
  int64_t start_ns = 0;
  int64_t end_ns = 0;
  int32_t address = 0;
  int16_t unit = 0;
  bool read = false;
  bool ok = false;
};

// One writer at a time: while recording, only one thread makes requests (the
// backend's I/O thread, or the baseline's loop). The reader (the benchmark
// thread) reads the events below count().
class Recorder {
 public:
  static constexpr size_t kCapacity = size_t{1} << 20;

  /// @pre no thread is recording (the previous writer is gone or idle).
  void Start() {
    if (events_ == nullptr) events_.reset(new BusEvent[kCapacity]);
    count_.store(0, std::memory_order_relaxed);
    full_.store(false, std::memory_order_relaxed);
    on_.store(true, std::memory_order_release);
  }
  void Stop() { on_.store(false, std::memory_order_release); }
  bool on() const { return on_.load(std::memory_order_acquire); }
  bool full() const { return full_.load(std::memory_order_relaxed); }

  void Add(const BusEvent& e) {
    const size_t n = count_.load(std::memory_order_relaxed);
    if (n == kCapacity) {
      full_.store(true, std::memory_order_relaxed);
      return;
    }
    events_[n] = e;
    count_.store(n + 1, std::memory_order_release);
  }
  size_t count() const { return count_.load(std::memory_order_acquire); }
  const BusEvent& operator[](size_t i) const { return events_[i]; }

 private:
  std::unique_ptr<BusEvent[]> events_;
  std::atomic<size_t> count_{0};
  std::atomic<bool> on_{false};
  std::atomic<bool> full_{false};
};

Recorder& TheRecorder() {
  static Recorder* r = new Recorder;
  return *r;
}

}  // namespace
}  // namespace d2delta::modbus

// The --wrap targets (bench/CMakeLists.txt): the linker sends every call of
// modbus_X in this executable (the backend's static library included) to
// __wrap_modbus_X; __real_modbus_X is libmodbus' own.
extern "C" {
int __real_modbus_read_registers(modbus_t* ctx, int addr, int nb,
                                 uint16_t* dest);
int __real_modbus_write_register(modbus_t* ctx, int reg_addr,
                                 const uint16_t value);
int __real_modbus_write_registers(modbus_t* ctx, int addr, int nb,
                                  const uint16_t* data);

int __wrap_modbus_read_registers(modbus_t* ctx, int addr, int nb,
                                 uint16_t* dest) {
  using d2delta::modbus::TheRecorder;
  if (!TheRecorder().on()) {
    return __real_modbus_read_registers(ctx, addr, nb, dest);
  }
  d2delta::modbus::BusEvent e;
  e.start_ns = d2delta::modbus::NowNs();
  const int r = __real_modbus_read_registers(ctx, addr, nb, dest);
  e.end_ns = d2delta::modbus::NowNs();
  e.address = addr;
  e.unit = static_cast<int16_t>(modbus_get_slave(ctx));
  e.read = true;
  e.ok = r == nb;
  TheRecorder().Add(e);
  return r;
}

int __wrap_modbus_write_register(modbus_t* ctx, int reg_addr,
                                 const uint16_t value) {
  using d2delta::modbus::TheRecorder;
  if (!TheRecorder().on()) {
    return __real_modbus_write_register(ctx, reg_addr, value);
  }
  d2delta::modbus::BusEvent e;
  e.start_ns = d2delta::modbus::NowNs();
  const int r = __real_modbus_write_register(ctx, reg_addr, value);
  e.end_ns = d2delta::modbus::NowNs();
  e.address = reg_addr;
  e.unit = static_cast<int16_t>(modbus_get_slave(ctx));
  e.ok = r == 1;
  TheRecorder().Add(e);
  return r;
}

int __wrap_modbus_write_registers(modbus_t* ctx, int addr, int nb,
                                  const uint16_t* data) {
  using d2delta::modbus::TheRecorder;
  if (!TheRecorder().on()) {
    return __real_modbus_write_registers(ctx, addr, nb, data);
  }
  d2delta::modbus::BusEvent e;
  e.start_ns = d2delta::modbus::NowNs();
  const int r = __real_modbus_write_registers(ctx, addr, nb, data);
  e.end_ns = d2delta::modbus::NowNs();
  e.address = addr;
  e.unit = static_cast<int16_t>(modbus_get_slave(ctx));
  e.ok = r == nb;
  TheRecorder().Add(e);
  return r;
}
}  // extern "C"

namespace d2delta::modbus {
namespace {

// ---------------------------------------------------------------------------
// Statistics.

struct Summary {
  size_t n = 0;
  double mean = 0.0;
  double sd = 0.0;  ///< Population standard deviation.
  double p99 = 0.0;
  double max = 0.0;
};

Summary Summarize(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  double sum = 0.0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  double sq = 0.0;
  for (double x : v) sq += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(sq / static_cast<double>(v.size()));
  std::sort(v.begin(), v.end());
  // Nearest rank.
  const size_t rank =
      static_cast<size_t>(std::ceil(0.99 * static_cast<double>(v.size())));
  s.p99 = v[std::max<size_t>(rank, 1) - 1];
  s.max = v.back();
  return s;
}

// ---------------------------------------------------------------------------
// Fixture pieces.

struct FakePair {
  std::unique_ptr<FakeDrive> theta1, theta4;

  absl::Status Start() {
    FakeDriveOptions o;
    o.unit_id = kTheta1Unit;
    auto f1 = FakeDrive::Start(o);
    if (!f1.ok()) return f1.status();
    o.unit_id = kTheta4Unit;
    auto f4 = FakeDrive::Start(o);
    if (!f4.ok()) return f4.status();
    theta1 = *std::move(f1);
    theta4 = *std::move(f4);
    return absl::OkStatus();
  }
};

// Generous timeouts, as the tests use on this 2-core machine: a scheduling
// stall must show up as a long cycle, not as a bus fault that ends the run.
// They do not change the traffic of a cycle.
constexpr int64_t kResponseTimeoutNs = 100'000'000;

ModbusBackendOptions BusOptions(const FakePair& fakes, double hz) {
  ModbusBackendOptions o;
  o.theta1.port = fakes.theta1->port();
  o.theta1.unit_id = kTheta1Unit;
  o.theta4.port = fakes.theta4->port();
  o.theta4.unit_id = kTheta4Unit;
  o.bus_cycle_hz = hz;
  o.response_timeout_ns = kResponseTimeoutNs;
  o.stale_feedback_ns = 300'000'000;
  o.watchdog_ms = 500;
  return o;
}

// The control loop's part: a setpoint every millisecond (absolute ticks), a
// slow small sine on both joints with its velocity feed-forward.
class SetpointFeeder {
 public:
  explicit SetpointFeeder(core::Backend* backend)
      : backend_(backend), start_(SteadyTime::now()), next_(start_) {}

  /// Sleeps until the next millisecond tick, then writes a setpoint.
  absl::StatusCode Tick() {
    next_ += std::chrono::milliseconds(1);
    const SteadyTime::time_point now = SteadyTime::now();
    if (next_ < now) next_ = now;  // late: no burst
    std::this_thread::sleep_until(next_);
    const double t = std::chrono::duration<double>(next_ - start_).count();
    constexpr double kAmplitudeRad = 0.05;
    constexpr double kOmega = 2.0 * 3.14159265358979323846 * 0.5;  // 0.5 Hz
    const double p = kAmplitudeRad * std::sin(kOmega * t);
    const double v = kAmplitudeRad * kOmega * std::cos(kOmega * t);
    return backend_->WriteSetpoint(core::JointSetpoint{{p, -p}, {v, -v}});
  }

 private:
  core::Backend* backend_;
  SteadyTime::time_point start_;
  SteadyTime::time_point next_;
};

// One bus cycle, from the recorded requests.
struct Cycle {
  int64_t start_ns = 0;       ///< theta1's statusword read begins.
  int64_t io_end_ns = 0;      ///< The cycle's last request ends.
  int64_t next_start_ns = 0;  ///< The next cycle begins.
  int64_t first_ns = 0;       ///< The first request (after the I/O sleep).
  int64_t requests_ns = 0;    ///< Sum of the requests' times.
  int64_t longest_ns = 0;     ///< The longest request.
  int transactions = 0;
  int failed = 0;
};

// Cuts the recorded requests into cycles as they arrive.
class CycleReader {
 public:
  explicit CycleReader(int statusword) : statusword_(statusword) {}

  /// The next complete cycle (one whose successor has begun), if any yet.
  bool Next(Cycle* c) {
    const Recorder& r = TheRecorder();
    const size_t n = r.count();
    for (; scan_ < n; ++scan_) {
      const BusEvent& e = r[scan_];
      if (!(e.read && e.unit == kTheta1Unit && e.address == statusword_)) {
        continue;
      }
      if (!have_start_) {  // requests before the first cycle start: skipped
        have_start_ = true;
        first_ = scan_;
        continue;
      }
      c->start_ns = r[first_].start_ns;
      c->io_end_ns = r[scan_ - 1].end_ns;
      c->next_start_ns = e.start_ns;
      c->transactions = static_cast<int>(scan_ - first_);
      c->first_ns = r[first_].end_ns - r[first_].start_ns;
      c->requests_ns = 0;
      c->longest_ns = 0;
      c->failed = 0;
      for (size_t i = first_; i < scan_; ++i) {
        c->requests_ns += r[i].end_ns - r[i].start_ns;
        c->longest_ns = std::max(c->longest_ns, r[i].end_ns - r[i].start_ns);
        c->failed += r[i].ok ? 0 : 1;
      }
      first_ = scan_++;
      return true;
    }
    return false;
  }

 private:
  const int statusword_;
  size_t scan_ = 0;
  size_t first_ = 0;
  bool have_start_ = false;
};

uint64_t BusErrors(const BusDiagnostics& d) {
  return d.timeouts + d.exceptions + d.crc_errors + d.other_errors;
}

// The baseline's mean round trip (us) from its last run in this process, for
// the cycles' x_round_trip counter; 0 if it did not run.
double g_round_trip_us = 0.0;

// ---------------------------------------------------------------------------
// Baseline: one raw Modbus TCP transaction.

void BM_ModbusRoundTrip(benchmark::State& state) {
  FakePair fakes;
  if (absl::Status s = fakes.Start(); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  // As the backend's link: Modbus TCP, response timeout, no byte timeout.
  modbus_t* ctx = modbus_new_tcp("127.0.0.1", fakes.theta1->port());
  modbus_set_slave(ctx, kTheta1Unit);
  modbus_set_response_timeout(ctx, 0,
                              static_cast<uint32_t>(kResponseTimeoutNs / 1000));
  modbus_set_byte_timeout(ctx, 0, 0);
  if (modbus_connect(ctx) != 0) {
    state.SkipWithError(modbus_strerror(errno));
    modbus_free(ctx);
    return;
  }
  const int statusword = RegisterMap{}.statusword;
  TheRecorder().Start();
  for (auto _ : state) {
    uint16_t value = 0;
    // Through the recording wrapper, as the backend's requests.
    if (modbus_read_registers(ctx, statusword, 1, &value) != 1) {
      state.SkipWithError(modbus_strerror(errno));
      break;
    }
    benchmark::DoNotOptimize(value);
  }
  TheRecorder().Stop();
  modbus_close(ctx);
  modbus_free(ctx);
  if (state.error_occurred()) return;
  state.SetItemsProcessed(state.iterations());

  const Recorder& r = TheRecorder();
  std::vector<double> rt_us;
  rt_us.reserve(r.count());
  for (size_t i = 0; i < r.count(); ++i) {
    rt_us.push_back(static_cast<double>(r[i].end_ns - r[i].start_ns) * 1e-3);
  }
  const Summary rt = Summarize(std::move(rt_us));
  g_round_trip_us = rt.mean;
  state.counters["rt_mean_us"] = rt.mean;
  state.counters["rt_sd_us"] = rt.sd;
  state.counters["rt_p99_us"] = rt.p99;
  state.counters["rt_max_us"] = rt.max;
}
BENCHMARK(BM_ModbusRoundTrip)->UseRealTime()->Unit(benchmark::kMicrosecond);

// ---------------------------------------------------------------------------
// The backend's bus cycle, both drives.

void BM_ModbusBusCycle(benchmark::State& state) {
  const double hz = static_cast<double>(state.range(0));
  FakePair fakes;
  if (absl::Status s = fakes.Start(); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  const ModbusBackendOptions options = BusOptions(fakes, hz);
  if (absl::Status s = options.Validate(); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  core::SteadyClock clock;
  std::unique_ptr<core::Backend> backend = NewModbusBackend(options, &clock);
  if (absl::Status s = backend->Open(); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  if (absl::Status s = backend->Enable(); !s.ok()) {
    state.SkipWithError(std::string(s.message()).c_str());
    return;
  }
  // Warm-up: ten cycles with setpoints (the enable transients pass).
  SetpointFeeder feeder(backend.get());
  BusDiagnostics d0;
  GetBusDiagnostics(*backend, &d0);
  for (BusDiagnostics d = d0; d.cycles < d0.cycles + 10;
       GetBusDiagnostics(*backend, &d)) {
    if (feeder.Tick() != absl::StatusCode::kOk) {
      state.SkipWithError(
          ("setpoint refused in warm-up: " + d.last_error).c_str());
      return;
    }
  }
  GetBusDiagnostics(*backend, &d0);

  CycleReader reader(options.registers.statusword);
  std::vector<double> period_us, io_us;
  uint64_t transactions = 0, failed = 0;
  double first_sum_us = 0.0, between_sum_us = 0.0, longest_us = 0.0;
  TheRecorder().Start();
  for (auto _ : state) {
    Cycle c;
    const int64_t give_up_ns = NowNs() + 2'000'000'000;
    bool got = true;
    while (!reader.Next(&c)) {
      const absl::StatusCode code = feeder.Tick();
      if (code != absl::StatusCode::kOk || TheRecorder().full() ||
          NowNs() > give_up_ns) {
        BusDiagnostics d;
        GetBusDiagnostics(*backend, &d);
        const std::string why =
            code != absl::StatusCode::kOk
                ? "setpoint refused (" + absl::StatusCodeToString(code) +
                      "): " + d.last_error
            : TheRecorder().full() ? std::string("request buffer full")
            : TheRecorder().count() == 0
                ? std::string("no request recorded (linked without --wrap?)")
                : "no bus cycle for 2 s: " + d.last_error;
        state.SkipWithError(why.c_str());
        got = false;
        break;
      }
    }
    if (!got) break;
    const double io_s = static_cast<double>(c.io_end_ns - c.start_ns) * 1e-9;
    state.SetIterationTime(io_s);
    io_us.push_back(io_s * 1e6);
    period_us.push_back(static_cast<double>(c.next_start_ns - c.start_ns) *
                        1e-3);
    first_sum_us += static_cast<double>(c.first_ns) * 1e-3;
    longest_us = std::max(longest_us, static_cast<double>(c.longest_ns) * 1e-3);
    between_sum_us +=
        static_cast<double>(c.io_end_ns - c.start_ns - c.requests_ns) * 1e-3;
    transactions += static_cast<uint64_t>(c.transactions);
    failed += static_cast<uint64_t>(c.failed);
  }
  TheRecorder().Stop();
  BusDiagnostics d1;
  GetBusDiagnostics(*backend, &d1);
  backend->Disable();
  backend.reset();  // before the fakes
  if (state.error_occurred()) return;
  state.SetItemsProcessed(state.iterations());

  const double configured_us = 1e6 / hz;
  const Summary period = Summarize(period_us);
  const Summary io = Summarize(io_us);
  const double cycles = static_cast<double>(io.n);
  const double tx_per_cycle = static_cast<double>(transactions) / cycles;
  size_t late = 0, overrun = 0;
  for (size_t i = 0; i < period_us.size(); ++i) {
    late += period_us[i] > 1.1 * configured_us ? 1 : 0;
    overrun += io_us[i] > configured_us ? 1 : 0;
  }
  auto& k = state.counters;
  k["configured_ms"] = configured_us * 1e-3;
  k["period_mean_ms"] = period.mean * 1e-3;
  // Jitter: the standard deviation (rare stalls of the VM dominate it) and
  // how far the 99th percentile lies above the mean.
  k["period_sd_us"] = period.sd;
  k["period_p99_ms"] = period.p99 * 1e-3;
  k["jitter_p99_us"] = period.p99 - period.mean;
  k["period_max_ms"] = period.max * 1e-3;
  k["achieved_hz"] = 1e6 / period.mean;
  // Periods more than 10% longer than configured; cycles whose bus I/O
  // alone took longer than the configured period.
  k["late_fraction"] = static_cast<double>(late) / cycles;
  k["overrun_fraction"] = static_cast<double>(overrun) / cycles;
  k["io_mean_us"] = io.mean;
  k["io_sd_us"] = io.sd;
  k["io_p99_us"] = io.p99;
  k["io_max_us"] = io.max;
  k["tx_per_cycle"] = tx_per_cycle;
  k["tx_us"] = io.mean / tx_per_cycle;
  // The cycle's first request (the fake drives' threads and the vCPUs may
  // have gone idle while the I/O thread slept), and the backend's own time
  // between the requests of a cycle (sequencer, locks, bookkeeping).
  k["tx_first_us"] = first_sum_us / cycles;
  k["between_tx_us"] = between_sum_us / cycles;
  // The longest single request (against response_timeout_ns).
  k["tx_max_us"] = longest_us;
  if (g_round_trip_us > 0.0) k["x_round_trip"] = io.mean / g_round_trip_us;
  // The backend's own figures (BusDiagnostics: the I/O thread's work per
  // cycle, lock and sequencer included): the mean over the measured cycles,
  // the maximum since Open (the enable sequence included).
  const double diag_cycles = static_cast<double>(d1.cycles - d0.cycles);
  if (diag_cycles > 0) {
    k["diag_mean_us"] =
        (d1.cycle_time_mean_s * static_cast<double>(d1.cycles) -
         d0.cycle_time_mean_s * static_cast<double>(d0.cycles)) /
        diag_cycles * 1e6;
  }
  k["diag_max_us"] = d1.cycle_time_max_s * 1e6;
  k["bus_errors"] = static_cast<double>(BusErrors(d1) - BusErrors(d0));
  k["failed_requests"] = static_cast<double>(failed);
}
// The highest rate ModbusBackendOptions accepts (1000 Hz), then 250 Hz and
// the default 200 Hz.
BENCHMARK(BM_ModbusBusCycle)
    ->ArgName("hz")
    ->Arg(1000)
    ->Arg(250)
    ->Arg(200)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace d2delta::modbus

BENCHMARK_MAIN();
