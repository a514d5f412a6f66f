// d2calib: offline calibration of the D2 from measured poses.
//
//   d2calib fit SAMPLES.csv [--config FILE] --out RESULT.json
//   d2calib suggest N [--config FILE] [--result RESULT.json] [--out FILE]
//   d2calib report RESULT.json
//   d2calib simulate (POSES.csv | --random N) [--truth FILE] [--sigma MM]
//                    [--seed S] [--out FILE]
//   d2calib merge CAPTURE.csv DEVICE.csv [--by index|time]
//                 [--time-tolerance-ms MS] [--device-columns KEY=NAME,...]
//                 [--index-column C --time-column C --x-column C
//                  --y-column C --sigma-column C] [--allow-extra-device-rows]
//                 --out SAMPLES.csv
//
// fit prints the report and writes it as JSON; suggest proposes N poses to
// measure (CSV with empty x_mm, y_mm); report prints a result file again;
// simulate fills poses with synthetic measurements of a "true" robot (for
// trying the tool; the truth file is a config whose nominal/frame is the
// truth); merge joins a capture (d2ctl calibrate capture) with the
// measuring device's export into samples for fit, after checking both for
// gaps. Units: mm and rad. docs/calibration.md.
//
// The result file is the JSON of d2delta.v1.CalibrationResult
// (result_json.h).
//
// Exit status: 0 ok; 1 any other verdict (too little redundancy, not
// converged, not identifiable, an invalid geometry: the report says which);
// 2 usage or input error.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "CLI/CLI.hpp"
#include "d2delta/calibration/calibrate.h"
#include "d2delta/calibration/config.h"
#include "d2delta/calibration/merge.h"
#include "d2delta/calibration/report.h"
#include "d2delta/calibration/result_json.h"
#include "d2delta/calibration/result_proto.h"
#include "d2delta/calibration/samples.h"
#include "d2delta/calibration/suggest.h"
#include "d2delta/core/kinematics.h"
#include "d2delta/core/singularity.h"

namespace {

using namespace d2delta::calibration;  // NOLINT: a small tool.
namespace core = d2delta::core;

constexpr int kExitOk = 0;
constexpr int kExitFitFailed = 1;
constexpr int kExitUsage = 2;

int InputError(const absl::Status& s) {
  std::fprintf(stderr, "error: %s\n", std::string(s.message()).c_str());
  return kExitUsage;
}

int ExitCodeOf(const CalibrationReport& r) {
  return r.verdict == Verdict::kOk ? kExitOk : kExitFitFailed;
}

absl::StatusOr<CalibrationConfig> LoadConfig(const std::string& path) {
  if (path.empty()) return CalibrationConfig{};
  return ReadConfigFile(path);
}

bool WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) {
    std::fprintf(stderr, "error: cannot write '%s'\n", path.c_str());
    return false;
  }
  return true;
}

int Fit(const std::string& samples_path, const std::string& config_path,
        const std::string& out_path, bool quiet) {
  absl::StatusOr<CalibrationConfig> config = LoadConfig(config_path);
  if (!config.ok()) return InputError(config.status());
  absl::StatusOr<std::vector<Sample>> samples = ReadSamplesFile(samples_path);
  if (!samples.ok()) return InputError(samples.status());
  absl::StatusOr<CalibrationReport> report =
      Calibrate(*samples, config->options);
  if (!report.ok()) return InputError(report.status());
  if (!quiet) std::fputs(ReportToText(*report).c_str(), stdout);
  if (!WriteFile(out_path, ReportToJson(*report))) return kExitUsage;
  std::fprintf(stderr, "wrote %s (verdict: %s)\n", out_path.c_str(),
               ToString(report->verdict));
  return ExitCodeOf(*report);
}

int Suggest(int count, const std::string& config_path,
            const std::string& result_path, const std::string& out_path) {
  absl::StatusOr<CalibrationConfig> config = LoadConfig(config_path);
  if (!config.ok()) return InputError(config.status());
  core::GeometrySpec estimate = config->options.nominal;
  DeviceFrame frame = config->options.nominal_frame;
  std::string origin = config_path.empty() ? "the default geometry"
                                           : "the configuration's nominal";
  if (!result_path.empty()) {
    std::string text;
    if (absl::Status s = ReadTextFile(result_path, &text); !s.ok()) {
      return InputError(s);
    }
    absl::StatusOr<d2delta::v1::CalibrationResult> r =
        ResultFromJson(text, result_path);
    if (!r.ok()) return InputError(r.status());
    // A legacy file's modes were words, not read: the configuration's stay.
    MergeProto(r->calibrated_geometry(), &estimate);
    frame = FromProto(r->device_frame());
    origin = "the fitted estimate of " + result_path;
  }
  absl::StatusOr<PoseSuggestion> s = SuggestPoses(
      estimate, frame, config->options.parameters, count, config->suggest);
  if (!s.ok()) return InputError(s.status());
  const std::string csv = SuggestionToCsv(*s);
  std::FILE* info = out_path.empty() ? stderr : stdout;
  std::fprintf(info,
               "%d poses chosen from %d valid candidates (D-optimal, greedy) "
               "for %s;\nlog det of the information matrix %.4f, condition "
               "number %.4g\n",
               count, s->candidates, origin.c_str(), s->log_det,
               s->condition_number);
  if (s->unspaced_picks > 0) {
    std::fprintf(info,
                 "(the last %d poses are closer than min_spacing_rad %.3g to "
                 "others: no spaced candidate was left)\n",
                 s->unspaced_picks, config->suggest.min_spacing_rad);
  }
  std::fprintf(info, "  #  %12s %12s   predicted tool point (mm)\n",
               "theta1_rad", "theta4_rad");
  for (size_t i = 0; i < s->poses.size(); ++i) {
    const SuggestedPose& p = s->poses[i];
    std::fprintf(info, "%3zu  %12.6f %12.6f   (%9.3f, %9.3f)\n", i + 1,
                 p.joints.theta1_rad, p.joints.theta4_rad, p.predicted.x_mm,
                 p.predicted.y_mm);
  }
  if (out_path.empty()) {
    std::fputs(csv.c_str(), stdout);
    return kExitOk;
  }
  if (!WriteFile(out_path, csv)) return kExitUsage;
  std::fprintf(stderr, "wrote %s: measure x_mm and y_mm at each pose\n",
               out_path.c_str());
  return kExitOk;
}

int Report(const std::string& path) {
  std::string text;
  if (absl::Status s = ReadTextFile(path, &text); !s.ok()) return InputError(s);
  absl::StatusOr<CalibrationReport> r = ReportFromJson(text, path);
  if (!r.ok()) return InputError(r.status());
  std::fputs(ReportToText(*r).c_str(), stdout);
  return ExitCodeOf(*r);
}

int Simulate(const std::string& poses_path, int random_count,
             const std::string& truth_path, double sigma_mm, uint64_t seed,
             const std::string& out_path) {
  absl::StatusOr<CalibrationConfig> truth = LoadConfig(truth_path);
  if (!truth.ok()) return InputError(truth.status());
  const core::GeometrySpec& spec = truth->options.nominal;
  absl::StatusOr<core::RobotGeometry> g = core::RobotGeometry::Create(spec);
  if (!g.ok()) return InputError(g.status());
  std::mt19937_64 rng(seed);
  std::vector<Sample> samples;
  if (!poses_path.empty()) {
    SampleReadOptions ro;
    ro.allow_unmeasured = true;
    absl::StatusOr<std::vector<Sample>> poses = ReadSamplesFile(poses_path, ro);
    if (!poses.ok()) return InputError(poses.status());
    samples = *poses;
  } else {
    const core::JointLimits& lim = spec.limits;
    std::uniform_real_distribution<double> t1(lim.theta1_min_rad,
                                              lim.theta1_max_rad);
    std::uniform_real_distribution<double> t4(lim.theta4_min_rad,
                                              lim.theta4_max_rad);
    int attempts = 0;
    while (static_cast<int>(samples.size()) < random_count) {
      if (++attempts > 1000 * random_count) {
        std::fprintf(stderr, "error: too few valid poses in the limits\n");
        return kExitUsage;
      }
      const core::JointAngles q{t1(rng), t4(rng)};
      absl::StatusOr<core::Configuration> pose = core::ForwardKinematics(*g, q);
      if (!pose.ok() || pose->working_mode != g->working_mode()) continue;
      if (core::MeasureSingularity(*g, *pose, {}).classification !=
          core::SingularityClass::kRegular) {
        continue;
      }
      Sample s;
      s.joints = q;
      samples.push_back(s);
    }
  }
  std::normal_distribution<double> noise(0.0, sigma_mm);
  for (Sample& s : samples) {
    absl::StatusOr<core::Point2Mm> m =
        PredictMeasurement(spec, truth->options.nominal_frame, s.joints);
    if (!m.ok()) return InputError(m.status());
    s.measured = {m->x_mm + noise(rng), m->y_mm + noise(rng)};
    s.measured_valid = true;
    s.sigma_mm = 0.0;
  }
  const std::string csv = SamplesToCsv(samples);
  if (out_path.empty()) {
    std::fputs(csv.c_str(), stdout);
    return kExitOk;
  }
  return WriteFile(out_path, csv) ? kExitOk : kExitUsage;
}

// Column flags (empty: not given) override --device-columns, which
// overrides the defaults.
struct MergeArgs {
  std::string capture_path, device_path, by = "index", device_columns;
  double time_tolerance_ms = 50.0;
  DeviceColumns columns_flags{"", "", "", "", ""};
  bool allow_extra_device_rows = false;
};

int Merge(const MergeArgs& a, const std::string& out_path) {
  MergeOptions options;
  options.key = a.by == "time" ? MergeKey::kTime : MergeKey::kIndex;
  options.time_tolerance = absl::Milliseconds(a.time_tolerance_ms);
  options.allow_extra_device_rows = a.allow_extra_device_rows;
  if (absl::Status s = ParseDeviceColumns(a.device_columns, &options.device);
      !s.ok()) {
    return InputError(s);
  }
  const DeviceColumns& f = a.columns_flags;
  DeviceColumns& c = options.device;
  const std::pair<const std::string*, std::string*> overrides[] = {
      {&f.index, &c.index},
      {&f.time, &c.time},
      {&f.x, &c.x},
      {&f.y, &c.y},
      {&f.sigma, &c.sigma}};
  for (const auto& [flag, name] : overrides) {
    if (!flag->empty()) *name = *flag;
  }
  absl::StatusOr<std::vector<Sample>> samples =
      MergeCaptureFiles(a.capture_path, a.device_path, options);
  if (!samples.ok()) return InputError(samples.status());
  if (!WriteFile(out_path, SamplesToCsv(*samples))) return kExitUsage;
  std::fprintf(stderr, "wrote %s: %zu samples (joined by %s)\n",
               out_path.c_str(), samples->size(), a.by.c_str());
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "d2calib: offline calibration of the D2 robot (mm, rad).\n"
      "Exit status: 0 ok, 1 fit not converged / not identifiable, 2 usage "
      "or input error."};
  app.require_subcommand(1);

  std::string samples_path, config_path, out_path, result_path, poses_path,
      truth_path;
  int count = 0;
  bool quiet = false;
  double sigma_mm = 0.05;
  uint64_t seed = 1;

  CLI::App* fit = app.add_subcommand("fit", "fit the model to samples");
  fit->add_option("samples", samples_path, "samples, CSV or .json")->required();
  fit->add_option("--config", config_path, "configuration (YAML or JSON)");
  fit->add_option("--out", out_path, "result file (JSON)")->required();
  fit->add_flag("--quiet", quiet, "do not print the report");

  CLI::App* suggest =
      app.add_subcommand("suggest", "propose poses to measure (D-optimal)");
  suggest->add_option("count", count, "number of poses")
      ->required()
      ->check(CLI::PositiveNumber);
  suggest->add_option("--config", config_path, "configuration");
  suggest->add_option("--result", result_path,
                      "use the fitted estimate of this result file");
  suggest->add_option("--out", out_path, "CSV to write (default: stdout)");

  CLI::App* report = app.add_subcommand("report", "print a result file");
  report->add_option("result", result_path, "result file (JSON)")->required();

  CLI::App* simulate = app.add_subcommand(
      "simulate", "synthetic measurements of a 'true' robot (for trying)");
  simulate->add_option("poses", poses_path, "poses CSV (e.g. from suggest)");
  simulate->add_option("--random", count, "instead: this many random poses")
      ->check(CLI::PositiveNumber);
  simulate->add_option("--truth", truth_path,
                       "config whose nominal and frame are the truth");
  simulate->add_option("--sigma", sigma_mm, "noise per coordinate, mm")
      ->check(CLI::NonNegativeNumber);
  simulate->add_option("--seed", seed, "random seed");
  simulate->add_option("--out", out_path, "CSV to write (default: stdout)");

  MergeArgs merge_args;
  CLI::App* merge = app.add_subcommand(
      "merge", "join a capture with the device's export into samples");
  merge
      ->add_option("capture", merge_args.capture_path,
                   "capture CSV (d2ctl calibrate capture)")
      ->required();
  merge
      ->add_option("device", merge_args.device_path,
                   "the measuring device's export (CSV)")
      ->required();
  merge->add_option("--by", merge_args.by, "join on index (default) or time")
      ->check(CLI::IsMember({"index", "time"}));
  merge
      ->add_option("--time-tolerance-ms", merge_args.time_tolerance_ms,
                   "joining by time: largest time difference (default 50)")
      ->check(CLI::NonNegativeNumber);
  merge->add_option("--device-columns", merge_args.device_columns,
                    "device column names: index=..,time=..,x=..,y=..,sigma=..");
  DeviceColumns& flags = merge_args.columns_flags;
  merge->add_option("--index-column", flags.index, "default index");
  merge->add_option("--time-column", flags.time, "default time");
  merge->add_option("--x-column", flags.x, "default x_mm");
  merge->add_option("--y-column", flags.y, "default y_mm");
  merge->add_option("--sigma-column", flags.sigma, "default sigma_mm");
  merge->add_flag("--allow-extra-device-rows",
                  merge_args.allow_extra_device_rows,
                  "device rows no capture row claims are no error");
  merge->add_option("--out", out_path, "samples CSV to write")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  if (fit->parsed()) return Fit(samples_path, config_path, out_path, quiet);
  if (suggest->parsed()) {
    return Suggest(count, config_path, result_path, out_path);
  }
  if (report->parsed()) return Report(result_path);
  if (merge->parsed()) return Merge(merge_args, out_path);
  if (poses_path.empty() == (count == 0)) {
    std::fprintf(stderr, "error: simulate needs either POSES or --random N\n");
    return kExitUsage;
  }
  return Simulate(poses_path, count, truth_path, sigma_mm, seed, out_path);
}
