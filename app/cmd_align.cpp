// nfbench align: run one north-finding algorithm on a recorded IMU file (format nfbench-imu-1):
// inertial-frame coarse alignment on the first seconds (docs/theory.md §8), then the chosen fine-alignment
// filter on the rest (§9). Prints the table-zero heading, the filter's σ, and the error when the
// file carries the simulated truth.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/imu_file.h"
#include "nf/core/units.h"
#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/rotation.h"

namespace nf::app {
namespace {

struct AlignArgs {
  std::string input;
  std::string algorithm;
  std::string params_path;
  std::optional<double> latitude_deg;
  std::optional<double> coarse_s;
  double every_s = 0.0;
  bool ext_z_only = false;
  bool allow_gaps = false;
  std::string lever_arm_m;       // "X,Y,Z", as the plan's mounting.lever_arm_m
  std::string misalignment_deg;  // "X,Y,Z", as the plan's mounting.misalignment_deg
};

est::TableProfile profileNeeded(est::Algorithm a) {
  switch (a) {
    case est::Algorithm::kFixed:
      return est::TableProfile::kStatic;
    case est::Algorithm::kTwoPosition:
      return est::TableProfile::kTwoPosition;
    default:
      return est::TableProfile::kContinuous;
  }
}

void printRow(const est::AlignmentFilter& f, const std::optional<double>& truth_rad) {
  const double heading_deg = units::radToDeg(est::wrapTwoPi(f.tableHeading()));
  std::cout << est::algorithmName(f.algorithm()) << ',' << std::setprecision(17) << f.time() << ',' << heading_deg
            << ',' << units::radToDeg(f.headingSigma()) << ',';
  if (truth_rad) std::cout << units::radToDeg(est::wrapPi(f.tableHeading() - *truth_rad));
  std::cout << '\n';
}

void run(const AlignArgs& args) {
  const std::optional<est::Algorithm> algorithm = est::algorithmFromName(args.algorithm);
  if (!algorithm) {
    throw std::runtime_error("--algorithm '" + args.algorithm + "' is not one of: " + est::algorithmNameList());
  }
  est::Parameters params = loadParamsOrReference(args.params_path);
  // The known mounting, as a plan's `mounting` gives it to the filters (docs/theory.md §6.6).
  bench::MountingConfig mounting;
  if (!args.lever_arm_m.empty()) {
    mounting.lever_arm_m =
        parseVector3Option("--lever-arm-m", args.lever_arm_m, "body frame [m]", bench::kLeverArmLimitM);
  }
  if (!args.misalignment_deg.empty()) {
    mounting.misalignment_deg = parseVector3Option("--misalignment-deg", args.misalignment_deg, "rotation vector [deg]",
                                                   bench::kMisalignmentLimitDeg);
  }
  params.mounting = bench::knownMounting(mounting);
  bench::ImuReadOptions read_options;
  read_options.allow_gaps = args.allow_gaps;
  const bench::ImuFileData data = bench::readImuFile(args.input, read_options);
  if (!data.gaps.empty()) {
    // Accepted, but never silently: the heading below was computed across the gaps.
    std::uint64_t missing = 0;
    double missing_s = 0.0;
    for (const bench::ImuTimeGap& g : data.gaps) {
      missing += g.missing_samples;
      missing_s += g.t_after_s - g.t_before_s - 1.0 / data.metadata.rate_hz;
    }
    std::cerr << "nfbench align: warning: " << args.input << ": " << data.gaps.size() << " time gap"
              << (data.gaps.size() == 1 ? "" : "s") << " (about " << missing << " rows, " << missing_s
              << " s missing; first at line " << data.gaps.front().line << ")\n";
  }
  const bench::ImuFileMetadata& meta = data.metadata;
  if (meta.profile != profileNeeded(*algorithm)) {
    throw std::runtime_error("--algorithm " + args.algorithm + " needs a " +
                             std::string(bench::tableProfileName(profileNeeded(*algorithm))) + " recording, but " +
                             args.input + " has profile=" + std::string(bench::tableProfileName(meta.profile)));
  }
  if (args.latitude_deg) {
    requireRange("--latitude", *args.latitude_deg, -89.0, 89.0);
    params.site.latitude = units::degToRad(*args.latitude_deg);
  } else if (meta.latitude_deg) {
    params.site.latitude = units::degToRad(*meta.latitude_deg);
  }
  if (meta.height_m) params.site.height = *meta.height_m;
  // §8: coarse alignment over an integer number of turns averages out the modulated x/y biases.
  double coarse_s = args.coarse_s.value_or(144.0);
  if (!args.coarse_s && meta.profile == est::TableProfile::kContinuous && meta.rotation_rate_deg_s > 0.0) {
    const double turn_s = 360.0 / meta.rotation_rate_deg_s;
    coarse_s = std::ceil(coarse_s / turn_s - 1e-9) * turn_s;
  }
  requireRange("--coarse", coarse_s, 1.0, 3600.0);
  requireRange("--every", args.every_s, 0.0, 86400.0);
  if (data.samples.empty() || data.samples.back().t < coarse_s + 1.0) {
    throw std::runtime_error(args.input + ": the record is shorter than --coarse " + std::to_string(coarse_s) +
                             " s plus 1 s of fine alignment");
  }

  est::InertialCoarseAlignment coarse(params.site, coarse_s);
  std::size_t k = 0;
  while (k < data.samples.size() && !coarse.complete()) coarse.addSample(data.samples[k++]);
  const est::ImuSample& last = data.samples[k - 1];
  if (!coarse.bodyToNav().allFinite()) {
    throw std::runtime_error(args.input + ": coarse alignment over the first " + numberText(coarse_s) +
                             " s gave no attitude: the dv_*_m_s columns sum to zero or beyond the range of a double");
  }
  // The fine filter starts from what this coarse alignment predicts (docs/theory.md §8.1): turning
  // with the record's rate when it rotates, at rest otherwise (a two-position record flips later).
  if (params.tuning.heading_prior_from_coarse) {
    est::CoarseSchedule schedule;
    schedule.duration = coarse_s;
    if (meta.profile == est::TableProfile::kContinuous)
      schedule.rotation_rate = meta.rotation_rate_deg_s * units::kRadPerDeg;
    params.tuning.init_heading_sigma =
        std::min(est::coarseHeadingBudget(params.imu, params.site, schedule).total, est::noHeadingInformationSigma());
  }
  est::AlignmentFilterOptions options;
  options.extended_z_row_only = args.ext_z_only;
  est::AlignmentFilter fine(*algorithm, params, coarse.bodyToNav(), last.t, last.table_angle, options);
  // A filter that cannot go on (innovation covariance not positive definite, a non-finite heading)
  // is told in the file's and the parameters' terms: what the operator can change.
  const auto degenerate = [&](const est::ImuSample& s, const std::string& what) {
    return std::runtime_error(args.input + ": at t_s = " + numberText(s.t) + ": the " + args.algorithm + " filter " +
                              what + " (samples beyond its range, or " + velocityNoiseHint(params, args.params_path) +
                              ")");
  };

  std::optional<double> truth;
  if (meta.true_heading_deg) truth = units::degToRad(*meta.true_heading_deg);
  std::cout << "algorithm,time_s,heading_deg,sigma_deg,error_deg\n";
  double next_report = last.t + args.every_s;
  for (; k < data.samples.size(); ++k) {
    try {
      fine.addSample(data.samples[k]);
    } catch (const std::runtime_error&) {
      throw degenerate(data.samples[k], "lost its covariance (innovation covariance not positive definite)");
    }
    if (!std::isfinite(fine.tableHeading()) || !std::isfinite(fine.headingSigma())) {
      throw degenerate(data.samples[k], "gave a non-finite heading or sigma");
    }
    if (args.every_s > 0.0 && fine.time() >= next_report - 1e-9) {
      printRow(fine, truth);
      next_report += args.every_s;
    }
  }
  if (args.every_s <= 0.0 || fine.time() < next_report - args.every_s - 1e-9) printRow(fine, truth);
}

}  // namespace

void addAlignCommand(CLI::App& app) {
  auto args = std::make_shared<AlignArgs>();
  CLI::App* cmd = app.add_subcommand("align", "Run one north-finding algorithm on a recorded IMU file");
  cmd->add_option("--input", args->input, "IMU file (nfbench-imu-1, see docs/imu-file-format.md)")->required();
  cmd->add_option("--algorithm", args->algorithm, "fixed|two-position|continuous|continuous-ext")->required();
  cmd->add_option("--params", args->params_path, "parameter file (JSON, lab units); default: reference set");
  cmd->add_option("--latitude", args->latitude_deg, "site latitude [deg] (default: the file's, else the parameters')");
  cmd->add_option("--coarse", args->coarse_s,
                  "coarse-alignment length [s] (default 144, rounded up to whole table turns)");
  cmd->add_option("--every", args->every_s, "also print a row every S seconds of fine alignment");
  cmd->add_flag("--allow-gaps", args->allow_gaps,
                "accept time gaps in the file (rows missing against rate_hz): counted and reported on stderr "
                "instead of refused");
  cmd->add_option("--lever-arm-m", args->lever_arm_m,
                  "known lever arm X,Y,Z [m]: the accelerometers' origin from the table axis point, body frame, each "
                  "in [-1, 1], as a plan's mounting.lever_arm_m; the filters remove its increments (default 0,0,0)");
  cmd->add_option("--misalignment-deg", args->misalignment_deg,
                  "known misalignment X,Y,Z [deg]: small rotation vector of the IMU from the table, each in [-5, 5], "
                  "as a plan's mounting.misalignment_deg; gives the table axis and the table zero (default 0,0,0)");
  cmd->add_flag("--ext-z-only", args->ext_z_only,
                "continuous-ext: use only the z row of the per-turn observation (robust to axis misalignment)");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
