// Calibration fit against scipy.optimize.least_squares (issue 5): both
// sides are benchmarks of this one run, ratios and the solution check by
// scripts/bench.sh and bench/report_ratios.py, figures in
// docs/dev/performance.md ("Calibration fit").
//
// The data: 1,000 poses uniform in the joint limits (valid in the robot's
// modes, away from singularities, as `d2calib simulate --random` draws them)
// of a "true" robot that differs from the nominal one by a few mm and mrad,
// measured by a device whose frame is off by about a mm and 2.5 mrad, with
// Gaussian noise of 0.05 mm per coordinate; fixed seed. Every identifiable
// parameter is free: L1..L5 (L6 fixed: only L5 - L6 is observable), both
// joint offsets and the device frame (10 unknowns). No robust loss, no
// holdout, nominal geometry and identity frame as start values, solver
// tolerance 1e-14 like scipy's.
//
// The samples are written to the CSV that `d2calib fit` and
// bench/scipy_calibration.py read (--samples_out), and the fit is made on
// the samples read back from that text, so both sides fit identical data.
//
//  - BM_CalibrationSolve: Calibrate() as users call it, with the issue's
//    tolerance (CalibrationOptions::solver_tolerance = 1e-14, the value of
//    scipy's xtol = ftol = gtol; the library's default is 1e-12); the time
//    is the Ceres solve only (manual time = the report's solver.time_s,
//    Ceres' total_time_in_seconds: preprocessing, every residual and
//    Jacobian evaluation, the linear solves), which is the work
//    least_squares() does;
//  - BM_CalibrationSolveDefaultTol: the same at the library's default
//    tolerance (1e-12), for reference;
//  - BM_CalibrateCall: the whole Calibrate() call (validation, problem
//    set-up, the solve, residual statistics, identifiability SVD,
//    covariance), wall time, for reference;
//  - BM_Scipy/METHOD/JAC (with --scipy_script): the baseline.
//    bench/scipy_calibration.py runs as a child process in --serve mode
//    (started once, it has read the same CSV); each iteration asks it for
//    one fit and takes the time it measured around least_squares() alone
//    (manual time), so the pipe and Python's start are not counted. Both
//    sides go through the same benchmark loop, repetitions and (with
//    --benchmark_enable_random_interleaving) interleaving, so a change of
//    the machine's load hits both.
// One item = one fit. --fit_out writes every fit's parameters (17 digits;
// Calibrate() at both tolerances, each scipy fit), the solvers' outcome and the
// largest difference of the fits' predicted positions (model minus measured,
// the library's model) as JSON.

#include <benchmark/benchmark.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "d2delta/calibration/calibrate.h"
#include "d2delta/calibration/options.h"
#include "d2delta/calibration/parameters.h"
#include "d2delta/calibration/report.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/core/geometry.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"
#include "model_fk.h"

namespace d2delta::calibration {
namespace {

constexpr int kSamples = 1000;
constexpr double kSigmaMm = 0.05;
constexpr uint64_t kSeed = 20261213;
// The tolerance, on both sides: Calibrate()'s solver_tolerance and
// scipy's xtol = ftol = gtol (bench/scipy_calibration.py's TOL).
constexpr double kTolerance = 1e-14;

// The true robot: the nominal one off by a few mm and mrad.
core::GeometrySpec Truth() {
  core::GeometrySpec g;
  g.l1_mm += 1.3;
  g.l2_mm -= 2.2;
  g.l3_mm += 1.8;
  g.l4_mm -= 0.9;
  g.l5_mm += 1.6;
  g.theta1_offset_rad = 0.004;
  g.theta4_offset_rad = -0.003;
  return g;
}

DeviceFrame TruthFrame() { return DeviceFrame{0.7, -1.2, 0.0025}; }

CalibrationOptions Options() {
  CalibrationOptions o;  // nominal = default geometry, identity frame
  o.parameters.SetFrameFree(true);
  o.default_sigma_mm = kSigmaMm;
  o.loss = LossKind::kNone;
  o.holdout_folds = 0;
  o.solver_tolerance = kTolerance;
  return o;
}

std::string SamplesCsv() {
  const core::GeometrySpec truth = Truth();
  const core::RobotGeometry g = core::RobotGeometry::Create(truth).value();
  std::mt19937_64 rng(kSeed);
  std::uniform_real_distribution<double> t1(truth.limits.theta1_min_rad,
                                            truth.limits.theta1_max_rad);
  std::uniform_real_distribution<double> t4(truth.limits.theta4_min_rad,
                                            truth.limits.theta4_max_rad);
  std::normal_distribution<double> noise(0.0, kSigmaMm);
  std::vector<Sample> samples;
  while (static_cast<int>(samples.size()) < kSamples) {
    const core::JointAngles q{t1(rng), t4(rng)};
    absl::StatusOr<core::Configuration> pose = core::ForwardKinematics(g, q);
    if (!pose.ok() || pose->working_mode != g.working_mode()) continue;
    if (core::MeasureSingularity(g, *pose, {}).classification !=
        core::SingularityClass::kRegular) {
      continue;
    }
    const core::Point2Mm m = PredictMeasurement(truth, TruthFrame(), q).value();
    Sample s;
    s.joints = q;
    s.measured = {m.x_mm + noise(rng), m.y_mm + noise(rng)};
    s.sigma_mm = 0.0;  // the default, kSigmaMm
    samples.push_back(s);
  }
  return SamplesToCsv(samples);
}

// The samples as read back from their CSV text (identical to the file).
const std::vector<Sample>& TheSamples() {
  static const auto* samples = new std::vector<Sample>(
      ParseSamplesCsv(SamplesCsv(), "bench_calibration").value());
  return *samples;
}

bool CheckReport(const absl::StatusOr<CalibrationReport>& r,
                 benchmark::State& state) {
  if (!r.ok()) {
    state.SkipWithError(std::string(r.status().message()).c_str());
    return false;
  }
  if (r->verdict != Verdict::kOk) {
    state.SkipWithError(ToString(r->verdict));
    return false;
  }
  return true;
}

void SetCounters(const CalibrationReport& r, benchmark::State& state) {
  state.SetItemsProcessed(state.iterations());
  state.counters["iterations"] = r.solver.iterations;
  state.counters["rms_mm"] = r.after.rms_mm;
}

void SolveBenchmark(benchmark::State& state,
                    const CalibrationOptions& options) {
  const std::vector<Sample>& samples = TheSamples();
  absl::StatusOr<CalibrationReport> r;
  for (auto _ : state) {
    r = Calibrate(samples, options);
    if (!CheckReport(r, state)) return;
    state.SetIterationTime(r->solver.time_s);
  }
  SetCounters(*r, state);
}

void BM_CalibrationSolve(benchmark::State& state) {
  SolveBenchmark(state, Options());
}
BENCHMARK(BM_CalibrationSolve)->UseManualTime()->Unit(benchmark::kMillisecond);

void BM_CalibrationSolveDefaultTol(benchmark::State& state) {
  CalibrationOptions options = Options();
  options.solver_tolerance = CalibrationOptions().solver_tolerance;
  SolveBenchmark(state, options);
}
BENCHMARK(BM_CalibrationSolveDefaultTol)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);

// The scipy fits of the baseline (METHOD/JAC of bench/scipy_calibration.py):
// least_squares' defaults (trf, 2-point differences; the gated baseline),
// and each method with the analytic Jacobian or with differences.
const char* const kScipyFits[] = {"trf/2-point", "lm/2-point", "trf/analytic",
                                  "lm/analytic"};

struct ScipyFit {
  std::string name;
  double time_s = 0.0;
  int nfev = 0;
  int njev = 0;  // -1: none reported (lm with differences)
  int status = 0;
  double cost = 0.0;
  ParameterVector params{};
  std::string message;
};

// bench/scipy_calibration.py --serve as a child process: one request line
// ("trf/2-point") per fit, one reply line ("ok TIME_S NFEV NJEV STATUS COST
// P0 .. P10 MESSAGE" or "error MESSAGE").
class ScipyServer {
 public:
  static std::unique_ptr<ScipyServer> Start(const std::string& python,
                                            const std::string& script,
                                            const std::string& samples) {
    int to_child[2], from_child[2];
    if (pipe(to_child) != 0) return nullptr;
    if (pipe(from_child) != 0) {
      close(to_child[0]);
      close(to_child[1]);
      return nullptr;
    }
    const pid_t pid = fork();
    if (pid < 0) return nullptr;
    if (pid == 0) {
      dup2(to_child[0], STDIN_FILENO);
      dup2(from_child[1], STDOUT_FILENO);
      close(to_child[0]);
      close(to_child[1]);
      close(from_child[0]);
      close(from_child[1]);
      std::vector<std::string> args = {python, script, samples, "--serve"};
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(python.c_str(), argv.data());
      std::perror("bench_calibration: exec of the scipy baseline");
      _exit(127);
    }
    close(to_child[0]);
    close(from_child[1]);
    auto server = std::unique_ptr<ScipyServer>(new ScipyServer);
    server->pid_ = pid;
    server->to_ = fdopen(to_child[1], "w");
    server->from_ = fdopen(from_child[0], "r");
    return server;
  }

  ~ScipyServer() {
    if (to_ != nullptr) std::fclose(to_);  // EOF: the child exits
    if (from_ != nullptr) std::fclose(from_);
    int status = 0;
    waitpid(pid_, &status, 0);
  }

  // One timed fit. False (with *error) if the child failed.
  bool Fit(const std::string& name, ScipyFit* fit, std::string* error) {
    std::fprintf(to_, "%s\n", name.c_str());
    std::fflush(to_);
    std::string line;
    for (int c = std::fgetc(from_); c != EOF && c != '\n';
         c = std::fgetc(from_)) {
      line += static_cast<char>(c);
    }
    std::istringstream in(line);
    std::string word;
    in >> word;
    if (word != "ok") {
      *error =
          line.empty() ? "the scipy baseline exited (see its stderr)" : line;
      return false;
    }
    fit->name = name;
    in >> fit->time_s >> fit->nfev >> fit->njev >> fit->status >> fit->cost;
    for (double& v : fit->params) in >> v;
    if (!in) {
      *error = "unreadable reply from the scipy baseline: " + line;
      return false;
    }
    std::getline(in >> std::ws, fit->message);
    return true;
  }

 private:
  ScipyServer() = default;
  pid_t pid_ = -1;
  std::FILE* to_ = nullptr;
  std::FILE* from_ = nullptr;
};

ScipyServer* g_scipy = nullptr;  // set in main() with --scipy_script

void BM_Scipy(benchmark::State& state, const std::string& name) {
  ScipyFit fit;
  std::string error;
  for (auto _ : state) {
    if (!g_scipy->Fit(name, &fit, &error)) {
      state.SkipWithError(error.c_str());
      return;
    }
    state.SetIterationTime(fit.time_s);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["nfev"] = fit.nfev;
}

void BM_CalibrateCall(benchmark::State& state) {
  const std::vector<Sample>& samples = TheSamples();
  const CalibrationOptions options = Options();
  absl::StatusOr<CalibrationReport> r;
  for (auto _ : state) {
    r = Calibrate(samples, options);
    if (!CheckReport(r, state)) return;
  }
  SetCounters(*r, state);
}
BENCHMARK(BM_CalibrateCall)->UseRealTime()->Unit(benchmark::kMillisecond);

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) std::fprintf(stderr, "error: cannot write '%s'\n", path.c_str());
  return static_cast<bool>(out);
}

// A JSON string literal (Ceres' messages have no control characters).
std::string Quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string Number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string ParamsJson(const ParameterVector& v, const char* indent) {
  std::string out = "{";
  for (const Parameter p : kAllParameters) {
    out += std::string(p == Parameter::kL1 ? "" : ",") + "\n" + indent + "  " +
           Quoted(ParameterName(p)) + ": " + Number(v[Index(p)]);
  }
  return out + "\n" + indent + "}";
}

std::string FitEntry(const std::string& name, const std::string& fields,
                     const ParameterVector& params) {
  return "    {\n      \"name\": " + Quoted(name) + ",\n" + fields +
         "      \"params\": " + ParamsJson(params, "      ") + "\n    }";
}

std::string Field(const char* key, const std::string& json_value) {
  return std::string("      \"") + key + "\": " + json_value + ",\n";
}

std::string CeresFields(double tolerance, bool converged,
                        const std::string& message, int iterations,
                        double time_s, double final_cost) {
  return Field("tolerance", Number(tolerance)) +
         Field("converged", converged ? "true" : "false") +
         Field("message", Quoted(message)) +
         Field("iterations", std::to_string(iterations)) +
         Field("time_s", Number(time_s)) +
         Field("final_cost", Number(final_cost));
}

// The largest distance between the predictions (model minus measured, in
// the robot frame: the residual times sigma) of two parameter vectors over
// the samples, with the library's model (model_fk.h).
double MaxPredictionDifferenceMm(const ParameterVector& a,
                                 const ParameterVector& b) {
  const int sign = core::Sign(Options().nominal.assembly_mode);
  double worst = 0.0;
  for (const Sample& s : TheSamples()) {
    double d[2][2];
    const ParameterVector* p[2] = {&a, &b};
    for (int k = 0; k < 2; ++k) {
      double fx = 0.0, fy = 0.0, mx = 0.0, my = 0.0;
      if (!internal::ModelForwardKinematics(p[k]->data(), s.joints.theta1_rad,
                                            s.joints.theta4_rad, sign, &fx,
                                            &fy)) {
        return std::nan("");
      }
      internal::DeviceToRobot(p[k]->data(), s.measured.x_mm, s.measured.y_mm,
                              &mx, &my);
      d[k][0] = fx - mx;
      d[k][1] = fy - my;
    }
    worst = std::max(worst, std::hypot(d[0][0] - d[1][0], d[0][1] - d[1][1]));
  }
  return worst;
}

// One fit of each kind outside the timed loops: parameters, the solvers'
// outcome (the times here are single runs, not the benchmark's) and the
// differences of the predictions. *ok = false if the scipy baseline failed.
std::string FitJson(bool* ok) {
  *ok = true;
  const CalibrationOptions options = Options();
  CalibrationOptions default_tol = options;
  default_tol.solver_tolerance = CalibrationOptions().solver_tolerance;
  // The gated fit (the tolerance) and the one at the default.
  const CalibrationReport reports[] = {
      Calibrate(TheSamples(), options).value(),
      Calibrate(TheSamples(), default_tol).value()};
  const CalibrationReport& r = reports[0];
  const char* const names[] = {"calibrate", "calibrate_default_tol"};
  std::vector<std::pair<std::string, ParameterVector>> ceres;
  for (int k = 0; k < 2; ++k) {
    ceres.emplace_back(names[k],
                       ToVector(reports[k].calibrated, reports[k].frame));
  }
  std::vector<ScipyFit> scipy;
  if (g_scipy != nullptr) {
    for (const char* name : kScipyFits) {
      ScipyFit fit;
      std::string error;
      if (!g_scipy->Fit(name, &fit, &error)) {
        std::fprintf(stderr, "error: scipy %s: %s\n", name, error.c_str());
        *ok = false;
        return "";
      }
      scipy.push_back(fit);
    }
  }
  double radius = 0.0;
  for (const Sample& s : TheSamples()) {
    radius = std::max(radius, std::hypot(s.measured.x_mm, s.measured.y_mm));
  }
  std::string out = "{\n  \"format\": \"d2delta-bench-calibration-2\",\n";
  out += "  \"samples\": " + std::to_string(r.sample_count) + ",\n";
  out += "  \"sigma_mm\": " + Number(kSigmaMm) + ",\n";
  out += "  \"seed\": " + std::to_string(kSeed) + ",\n";
  out += "  \"max_measured_radius_mm\": " + Number(radius) + ",\n";
  out += "  \"free\": [";
  for (size_t i = 0; i < r.free_parameters.size(); ++i) {
    out += std::string(i == 0 ? "" : ", ") +
           Quoted(ParameterName(r.free_parameters[i]));
  }
  out +=
      "],\n  \"truth\": " + ParamsJson(ToVector(Truth(), TruthFrame()), "  ");
  out += ",\n  \"calibrate_verdict\": " + Quoted(ToString(r.verdict));
  out += ",\n  \"ceres\": [\n";
  for (int k = 0; k < 2; ++k) {
    const SolverReport& sr = reports[k].solver;
    out += std::string(k == 0 ? "" : ",\n") +
           FitEntry(names[k],
                    CeresFields(k == 0 ? options.solver_tolerance
                                       : default_tol.solver_tolerance,
                                sr.converged, sr.message, sr.iterations,
                                sr.time_s, sr.final_cost),
                    ceres[static_cast<size_t>(k)].second);
  }
  out += "\n  ],\n  \"scipy\": [";
  for (size_t i = 0; i < scipy.size(); ++i) {
    const ScipyFit& f = scipy[i];
    std::string fields = Field("tolerance", Number(kTolerance)) +
                         Field("status", std::to_string(f.status)) +
                         Field("message", Quoted(f.message)) +
                         Field("nfev", std::to_string(f.nfev)) +
                         Field("njev", f.njev < 0 ? std::string("null")
                                                  : std::to_string(f.njev)) +
                         Field("time_s", Number(f.time_s)) +
                         Field("cost", Number(f.cost));
    std::string vs = "{";
    for (size_t k = 0; k < ceres.size(); ++k) {
      vs += std::string(k == 0 ? "" : ", ") + Quoted(ceres[k].first) + ": " +
            Number(MaxPredictionDifferenceMm(ceres[k].second, f.params));
    }
    fields += Field("max_prediction_diff_mm", vs + "}");
    out +=
        std::string(i == 0 ? "\n" : ",\n") + FitEntry(f.name, fields, f.params);
  }
  out += "\n  ]\n}\n";
  return out;
}

// Takes --NAME=VALUE out of argv.
bool TakeFlag(const char* name, int* argc, char** argv, std::string* value) {
  const size_t n = std::strlen(name);
  for (int i = 1; i < *argc; ++i) {
    if (std::strncmp(argv[i], name, n) == 0 && argv[i][n] == '=') {
      *value = argv[i] + n + 1;
      for (int j = i; j + 1 < *argc; ++j) argv[j] = argv[j + 1];
      --*argc;
      return true;
    }
  }
  return false;
}

}  // namespace
}  // namespace d2delta::calibration

// Flags besides Google Benchmark's:
//   --samples_out=CSV     write the samples (required with --scipy_script)
//   --fit_out=JSON        write every fit's parameters and outcome
//   --scipy_script=PATH   bench/scipy_calibration.py: add the scipy baseline
//   --python=PATH         its interpreter (default /usr/bin/python3)
int main(int argc, char** argv) {
  namespace calib = d2delta::calibration;
  std::string samples_out, fit_out, script, python = "/usr/bin/python3";
  calib::TakeFlag("--samples_out", &argc, argv, &samples_out);
  calib::TakeFlag("--fit_out", &argc, argv, &fit_out);
  calib::TakeFlag("--scipy_script", &argc, argv, &script);
  calib::TakeFlag("--python", &argc, argv, &python);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  if (!script.empty() && samples_out.empty()) {
    std::fprintf(stderr, "error: --scipy_script needs --samples_out\n");
    return 2;
  }
  if (!samples_out.empty() &&
      !calib::WriteFile(samples_out,
                        calib::SamplesToCsv(calib::TheSamples()))) {
    return 2;
  }
  std::unique_ptr<calib::ScipyServer> scipy;
  if (!script.empty()) {
    signal(SIGPIPE, SIG_IGN);  // a dead child is reported, not fatal
    scipy = calib::ScipyServer::Start(python, script, samples_out);
    if (scipy == nullptr) {
      std::perror("error: cannot start the scipy baseline");
      return 2;
    }
    calib::g_scipy = scipy.get();
    for (const char* name : calib::kScipyFits) {
      benchmark::RegisterBenchmark(("BM_Scipy/" + std::string(name)).c_str(),
                                   calib::BM_Scipy, std::string(name))
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
  if (!fit_out.empty()) {
    bool ok = true;
    const std::string json = calib::FitJson(&ok);
    if (!ok || !calib::WriteFile(fit_out, json)) return 2;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
