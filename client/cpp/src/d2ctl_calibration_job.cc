#include "d2ctl_calibration_job.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "d2ctl_common.h"
#include "d2delta/util/file_text.h"

namespace d2delta::client::cli {
namespace {

namespace v1 = d2delta::v1;

struct JobArgs {
  std::string samples;
  std::vector<std::string> free;
  std::string loss = "none";
  std::optional<double> loss_scale, sigma_mm, outlier_threshold,
      solver_tolerance;
  std::optional<int> holdout_folds;
  std::vector<std::string> priors;  // name=sigma[@value]
  std::string label;
  std::string out;
  bool apply = false;
  bool quiet = false;
  std::string name;  // job, cancel
};

struct JobCommands {
  CLI::App* fit = nullptr;
  CLI::App* jobs = nullptr;
  CLI::App* job = nullptr;
  CLI::App* cancel = nullptr;
};

JobArgs& Args() {
  static JobArgs args;
  return args;
}
JobCommands& Commands() {
  static JobCommands commands;
  return commands;
}

const char* StateName(v1::CalibrationJob::State s) {
  switch (s) {
    case v1::CalibrationJob::STATE_QUEUED:
      return "queued";
    case v1::CalibrationJob::STATE_RUNNING:
      return "running";
    case v1::CalibrationJob::STATE_SUCCEEDED:
      return "succeeded";
    case v1::CalibrationJob::STATE_FAILED:
      return "failed";
    case v1::CalibrationJob::STATE_CANCELLED:
      return "cancelled";
    default:
      return "unknown";
  }
}

const char* VerdictName(v1::CalibrationResult::Verdict v) {
  switch (v) {
    case v1::CalibrationResult::VERDICT_OK:
      return "ok";
    case v1::CalibrationResult::VERDICT_LOW_REDUNDANCY:
      return "low_redundancy";
    case v1::CalibrationResult::VERDICT_NOT_CONVERGED:
      return "not_converged";
    case v1::CalibrationResult::VERDICT_NOT_IDENTIFIABLE:
      return "not_identifiable";
    case v1::CalibrationResult::VERDICT_INVALID_GEOMETRY:
      return "invalid_geometry";
    default:
      return "unknown";
  }
}

const char* StageName(v1::CalibrationProgress::Stage s) {
  switch (s) {
    case v1::CalibrationProgress::STAGE_FIT:
      return "fit";
    case v1::CalibrationProgress::STAGE_UNCERTAINTY:
      return "uncertainty";
    case v1::CalibrationProgress::STAGE_HOLDOUT:
      return "holdout";
    default:
      return "-";
  }
}

bool IsFinalState(v1::CalibrationJob::State s) {
  return s == v1::CalibrationJob::STATE_SUCCEEDED ||
         s == v1::CalibrationJob::STATE_FAILED ||
         s == v1::CalibrationJob::STATE_CANCELLED;
}

void PrintJobLine(const v1::CalibrationJob& j) {
  std::printf("%-20s %-9s %5d samples  from v%d", j.name().c_str(),
              StateName(j.state()), j.sample_count(),
              j.start_geometry_version());
  if (j.has_result()) {
    std::printf("  verdict %s  rms %.4f mm", VerdictName(j.result().verdict()),
                j.result().after().rms_mm());
  }
  if (j.has_error()) std::printf("  %s", j.error().message().c_str());
  if (!j.label().empty()) std::printf("  \"%s\"", j.label().c_str());
  std::printf("\n");
}

// Progress on stderr, one line per update, so stdout stays the report.
void PrintProgress(const v1::CalibrationJob& j) {
  const v1::CalibrationProgress& p = j.progress();
  std::string where = StageName(p.stage());
  if (p.stage() == v1::CalibrationProgress::STAGE_HOLDOUT) {
    absl::StrAppend(&where, " fold ", p.fold(), "/", p.folds());
  }
  std::fprintf(stderr, "%s: %-9s %-16s iteration %3d  cost %-12.6g %3.0f%%\n",
               j.name().c_str(), StateName(j.state()), where.c_str(),
               p.iteration(), p.cost(), 100.0 * p.fraction_done());
}

absl::Status ReadFile(const std::string& path, std::string* text) {
  absl::StatusOr<std::string> read = util::ReadFileText(path);
  if (!read.ok()) return read.status();
  *text = *std::move(read);
  return absl::OkStatus();
}

absl::Status WriteFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!(out << text) || !out.flush()) {
      return absl::PermissionDeniedError(absl::StrCat("cannot write ", tmp));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    return absl::PermissionDeniedError(absl::StrCat("cannot write ", path));
  }
  return absl::OkStatus();
}

// "l2_mm=0.5" or "l2_mm=0.5@151.7": a prior of sigma 0.5 (at 151.7).
absl::StatusOr<v1::CalibrationPrior> ParsePrior(const std::string& text) {
  const std::vector<std::string> parts = absl::StrSplit(text, '=');
  v1::CalibrationPrior p;
  if (parts.size() == 2) {
    p.set_parameter(parts[0]);
    const std::vector<std::string> sv = absl::StrSplit(parts[1], '@');
    double sigma = 0.0, value = 0.0;
    if ((sv.size() == 1 || sv.size() == 2) && absl::SimpleAtod(sv[0], &sigma)) {
      p.set_sigma(sigma);
      if (sv.size() == 1) return p;
      if (absl::SimpleAtod(sv[1], &value)) {
        p.set_value(value);
        return p;
      }
    }
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "--prior '", text, "' is not NAME=SIGMA or NAME=SIGMA@VALUE"));
}

absl::StatusOr<v1::CreateCalibrationJobRequest> BuildRequest(const JobArgs& a) {
  v1::CreateCalibrationJobRequest req;
  // The job reads CSV text (samples_csv): a JSON file would be refused
  // line by line as CSV, saying nothing useful.
  if (absl::EndsWithIgnoreCase(a.samples, ".json")) {
    return absl::InvalidArgumentError(absl::StrCat(
        "samples '", a.samples,
        "': a server fit takes a samples CSV file; JSON samples are for "
        "d2calib fit"));
  }
  std::string text;
  if (absl::Status s = ReadFile(a.samples, &text); !s.ok()) return s;
  req.set_samples_csv(text);
  req.set_label(a.label.empty() ? absl::StrCat("d2ctl fit ", a.samples)
                                : a.label);
  v1::CalibrationOptions* o = req.mutable_options();
  for (const std::string& f : a.free) {
    for (absl::string_view name : absl::StrSplit(f, ',', absl::SkipEmpty())) {
      o->add_free_parameters(std::string(name));
    }
  }
  for (const std::string& p : a.priors) {
    absl::StatusOr<v1::CalibrationPrior> prior = ParsePrior(p);
    if (!prior.ok()) return prior.status();
    *o->add_priors() = *prior;
  }
  if (a.loss == "huber") {
    o->set_loss(v1::CALIBRATION_LOSS_HUBER);
  } else if (a.loss == "cauchy") {
    o->set_loss(v1::CALIBRATION_LOSS_CAUCHY);
  } else {
    o->set_loss(v1::CALIBRATION_LOSS_NONE);
  }
  if (a.loss_scale) o->set_loss_scale(*a.loss_scale);
  if (a.sigma_mm) o->set_default_sigma_mm(*a.sigma_mm);
  if (a.outlier_threshold) o->set_outlier_threshold(*a.outlier_threshold);
  if (a.holdout_folds) o->set_holdout_folds(*a.holdout_folds);
  if (a.solver_tolerance) o->set_solver_tolerance(*a.solver_tolerance);
  return req;
}

// Prints the final job's report (text or --json) and writes --out (the
// server's report_json: the result message's JSON as d2calib writes it,
// calibration/result_json.h, from the server's own version of the schema);
// the exit status of a finished job: 0 for the verdict ok, else 1.
int Report(const v1::CalibrationJob& job, const std::string& out) {
  if (!out.empty() && job.has_result()) {
    if (absl::Status s = WriteFile(out, job.result().report_json()); !s.ok()) {
      return Fail(s);
    }
  }
  if (g_json) {
    PrintJson(job);
  } else if (job.has_result()) {
    std::printf("%s", job.result().report_text().c_str());
  } else {
    PrintJobLine(job);
  }
  if (job.state() != v1::CalibrationJob::STATE_SUCCEEDED) {
    std::fprintf(stderr, "d2ctl: %s %s: %s\n", job.name().c_str(),
                 StateName(job.state()), job.error().message().c_str());
    return 1;
  }
  return job.result().verdict() == v1::CalibrationResult::VERDICT_OK ? 0 : 1;
}

int RunFit(Client& client, const std::string& holder) {
  const JobArgs& a = Args();
  absl::StatusOr<v1::CreateCalibrationJobRequest> req = BuildRequest(a);
  if (!req.ok()) return Fail(req.status());
  absl::StatusOr<v1::CreateCalibrationJobResponse> created =
      client.CreateCalibrationJob(*req);
  if (!created.ok()) return Fail(created.status());
  const std::string name = created->job().name();
  if (!a.quiet) std::fprintf(stderr, "%s created\n", name.c_str());
  absl::StatusOr<v1::CalibrationJob> done = client.WatchCalibrationJob(
      name, a.quiet ? std::function<void(const v1::CalibrationJob&)>()
                    : PrintProgress);
  if (!done.ok()) return Fail(done.status());
  const int code = Report(*done, a.out);
  if (code != 0 || !a.apply) return code;
  absl::StatusOr<std::unique_ptr<Lease>> lease = client.TakeLease(holder);
  if (!lease.ok()) return Fail(lease.status());
  const int applied = ApplyJobResult(client, name);
  (*lease)->Release();
  return applied;
}

absl::StatusOr<v1::CalibrationJob> GetFull(Client& client,
                                           const std::string& name) {
  v1::GetCalibrationJobRequest req;
  req.set_name(name);
  req.set_view(v1::CALIBRATION_JOB_VIEW_FULL);
  absl::StatusOr<v1::GetCalibrationJobResponse> r =
      client.GetCalibrationJob(req);
  if (!r.ok()) return r.status();
  return r->job();
}

}  // namespace

void AddCalibrationJobCommands(CLI::App& calibrate) {
  JobArgs& a = Args();
  JobCommands& c = Commands();
  c.fit = calibrate.add_subcommand(
      "fit", "fit the geometry to samples in the server (a job)");
  c.fit->add_option("samples", a.samples, "samples CSV (d2calib's format)")
      ->required();
  c.fit->add_option("--free", a.free,
                    "parameters to fit, comma-separated (default l1_mm..l5_mm,"
                    "theta1_offset_rad,theta4_offset_rad; 'frame' for the "
                    "device frame)");
  c.fit->add_option("--loss", a.loss, "robust loss")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  c.fit->add_option("--loss-scale", a.loss_scale, "in multiples of sigma");
  c.fit->add_option("--sigma-mm", a.sigma_mm,
                    "measurement sigma of samples without their own");
  c.fit->add_option("--outlier-threshold", a.outlier_threshold,
                    "|residual| / sigma reported as an outlier");
  c.fit->add_option("--holdout-folds", a.holdout_folds,
                    "k-fold holdout (0: off)");
  c.fit->add_option("--prior", a.priors, "NAME=SIGMA[@VALUE], repeatable");
  c.fit->add_option("--solver-tolerance", a.solver_tolerance,
                    "relative tolerance of the solver (default 1e-12)");
  c.fit->add_option("--label", a.label, "kept with the job and the version");
  c.fit->add_option("--out", a.out, "write the report JSON here");
  c.fit->add_flag("--apply", a.apply,
                  "apply the result when the verdict is ok (needs the lease)");
  c.fit->add_flag("-q,--quiet", a.quiet, "no progress lines");
  c.jobs = calibrate.add_subcommand("jobs", "the server's calibration jobs");
  c.job = calibrate.add_subcommand("job", "one job's state and report");
  c.job->add_option("name", a.name, "calibrationJobs/N")->required();
  c.job->add_option("--out", a.out, "write the report JSON here");
  c.cancel = calibrate.add_subcommand("cancel", "cancel a job");
  c.cancel->add_option("name", a.name, "calibrationJobs/N")->required();
}

std::optional<int> RunCalibrationJobCommand(Client& client,
                                            const std::string& holder) {
  const JobCommands& c = Commands();
  const JobArgs& a = Args();
  if (c.fit != nullptr && c.fit->parsed()) return RunFit(client, holder);
  if (c.jobs != nullptr && c.jobs->parsed()) {
    return Show(client.ListCalibrationJobs(),
                [](const v1::ListCalibrationJobsResponse& r) {
                  for (const v1::CalibrationJob& j : r.jobs()) PrintJobLine(j);
                  return 0;
                });
  }
  if (c.job != nullptr && c.job->parsed()) {
    absl::StatusOr<v1::CalibrationJob> job = GetFull(client, a.name);
    if (!job.ok()) return Fail(job.status());
    if (!IsFinalState(job->state())) {
      if (g_json) {
        PrintJson(*job);
      } else {
        PrintJobLine(*job);
        PrintProgress(*job);
      }
      return 0;
    }
    return Report(*job, a.out);
  }
  if (c.cancel != nullptr && c.cancel->parsed()) {
    v1::CancelCalibrationJobRequest req;
    req.set_name(a.name);
    return Show(client.CancelCalibrationJob(req),
                [](const v1::CancelCalibrationJobResponse& r) {
                  PrintJobLine(r.job());
                  return 0;
                });
  }
  return std::nullopt;
}

int ApplyJobResult(Client& client, const std::string& name) {
  v1::ApplyCalibrationRequest req;
  req.set_lease_id(client.lease_id());
  req.set_job(name);
  return Show(
      client.ApplyCalibration(req), [](const v1::ApplyCalibrationResponse& r) {
        const v1::CalibrationVersion& v = r.applied();
        std::printf("applied as v%d: %s\n", v.version(), v.source().c_str());
        return 0;
      });
}

}  // namespace d2delta::client::cli
