// nfbench simulate-imu: write a simulated IMU record (file format nfbench-imu-1,
// docs/imu-file-format.md) from the truth model of docs/theory.md §2.4.
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/imu_file.h"
#include "nf/core/units.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/input/output_file.h"

namespace nf::app {
namespace {

struct SimulateArgs {
  std::string params_path;
  std::optional<double> duration_s;
  double rate_hz = 25.0;
  std::string out_path;
  std::uint64_t seed = 1;
  std::optional<double> rotation_rate_deg_s;
  std::string profile;
  std::optional<double> flip_time_s;
  std::optional<double> flip_duration_s;
  std::optional<double> latitude_deg;
  double heading_deg = 0.0;
  double tilt_pitch_deg = 0.0;
  double tilt_roll_deg = 0.0;
  std::string lever_arm_m;       // "X,Y,Z", the simulated truth (a plan's devices.simulation)
  std::string misalignment_deg;  // "X,Y,Z"
};

void run(const SimulateArgs& args) {
  const est::Parameters params = loadParamsOrReference(args.params_path);

  const double duration = args.duration_s.value_or(params.schedule.duration);
  requireRange("--duration", duration, 0.001, 86400.0);
  requireRange("--rate", args.rate_hz, 1.0, 10000.0);
  // Count samples with a little slack so that e.g. 600 s × 25 Hz is 15000, not 14999.
  const auto samples = static_cast<std::uint64_t>(std::floor(duration * args.rate_hz + 1e-6));
  if (samples == 0) throw std::runtime_error("--duration × --rate gives no sample (need at least 1/rate s)");
  requireRange("--heading", args.heading_deg, -360.0, 360.0);
  requireRange("--tilt-pitch", args.tilt_pitch_deg, -30.0, 30.0);
  requireRange("--tilt-roll", args.tilt_roll_deg, -30.0, 30.0);
  if (args.latitude_deg) requireRange("--latitude", *args.latitude_deg, -89.0, 89.0);

  std::string profile_name = args.profile;
  if (profile_name.empty()) profile_name = args.rotation_rate_deg_s ? "continuous" : "static";
  const std::optional<est::TableProfile> profile = bench::tableProfileFromName(profile_name);
  if (!profile) {
    throw std::runtime_error("--profile '" + profile_name + "' is not one of: static, two-position, continuous");
  }
  if (args.rotation_rate_deg_s && *profile != est::TableProfile::kContinuous) {
    throw std::runtime_error("--rotation-rate applies only to --profile continuous (got --profile " + profile_name +
                             ")");
  }
  if ((args.flip_time_s || args.flip_duration_s) && *profile != est::TableProfile::kTwoPosition) {
    throw std::runtime_error("--flip-time/--flip-duration apply only to --profile two-position (got --profile " +
                             profile_name + ")");
  }

  est::SimulationConfig config;
  config.site = params.site;
  if (args.latitude_deg) config.site.latitude = units::degToRad(*args.latitude_deg);
  config.errors = params.imu;
  config.sample_rate = args.rate_hz;
  config.table_heading = units::degToRad(args.heading_deg);
  config.table_pitch = units::degToRad(args.tilt_pitch_deg);
  config.table_roll = units::degToRad(args.tilt_roll_deg);
  if (!args.lever_arm_m.empty()) {
    const auto r = parseVector3Option("--lever-arm-m", args.lever_arm_m, "body frame [m]", bench::kLeverArmLimitM);
    config.lever_arm = Eigen::Vector3d(r.data());
  }
  if (!args.misalignment_deg.empty()) {
    const auto mu = parseVector3Option("--misalignment-deg", args.misalignment_deg, "rotation vector [deg]",
                                       bench::kMisalignmentLimitDeg);
    config.mounting_misalignment = Eigen::Vector3d(mu.data()) * units::kRadPerDeg;
  }

  bench::ImuFileMetadata meta;
  meta.rate_hz = args.rate_hz;
  meta.profile = *profile;
  std::ostringstream motion_text;
  switch (*profile) {
    case est::TableProfile::kStatic:
      config.motion = est::TableMotion::fixed();
      motion_text << "static";
      break;
    case est::TableProfile::kContinuous: {
      const double rate_deg_s = args.rotation_rate_deg_s.value_or(params.schedule.rotation_rate * units::kDegPerRad);
      if (!(std::abs(rate_deg_s) >= 0.1 && std::abs(rate_deg_s) <= 360.0)) {
        std::ostringstream s;
        s << "--rotation-rate = " << rate_deg_s << " is out of range: |rate| in [0.1, 360] deg/s";
        throw std::runtime_error(s.str());
      }
      config.motion = est::TableMotion::continuous(units::degToRad(rate_deg_s));
      meta.rotation_rate_deg_s = rate_deg_s;
      motion_text << "continuous " << rate_deg_s << " deg/s";
      break;
    }
    case est::TableProfile::kTwoPosition: {
      const double flip_duration = args.flip_duration_s.value_or(params.schedule.flip_duration);
      requireRange("--flip-duration", flip_duration, 0.1, 600.0);
      if (flip_duration > duration) {
        std::ostringstream s;
        s << "--duration = " << duration << " is shorter than the flip (--flip-duration = " << flip_duration << " s)";
        throw std::runtime_error(s.str());
      }
      double flip_time = args.flip_time_s.value_or(params.schedule.flip_time);
      if (!args.flip_time_s && flip_time + flip_duration > duration) {
        // The default schedule (300 s + 18 s) does not fit a short record: centre the flip, as
        // `nfbench covariance` does, rather than silently writing static data.
        flip_time = 0.5 * (duration - flip_duration);
        std::cerr << "nfbench simulate-imu: note: the flip is moved to t = " << flip_time << " s to fit the duration\n";
      }
      requireRange("--flip-time", flip_time, 0.0, duration - flip_duration);
      config.motion = est::TableMotion::twoPosition(flip_time, flip_duration);
      meta.flip_time_s = flip_time;
      meta.flip_duration_s = flip_duration;
      motion_text << "two-position, flip at " << flip_time << " s for " << flip_duration << " s";
      break;
    }
    case est::TableProfile::kSampled:
      throw std::logic_error("--profile: a recorded table motion has no profile name");
  }
  meta.latitude_deg = units::radToDeg(config.site.latitude);
  meta.height_m = config.site.height;
  meta.seed = args.seed;
  meta.true_heading_deg = args.heading_deg;
  meta.true_pitch_deg = args.tilt_pitch_deg;
  meta.true_roll_deg = args.tilt_roll_deg;

  // The old file stays until the record is complete (docs/input-files.md "Output files"): a
  // truncated file would look like a short record to `align`.
  input::OutputFile output(args.out_path, "--out", {{args.params_path, "--params"}});
  est::ImuSimulator sim(config, args.seed);
  try {
    bench::ImuFileWriter writer(output.stream(), meta, output.name());
    for (std::uint64_t k = 0; k < samples; ++k) writer.write(sim.next());
  } catch (const bench::ImuFileError&) {
    output.throwIfFailed();  // the errno of a failed write (a full disk) says more
    throw;
  }
  output.commit();

  std::cerr << "nfbench simulate-imu: wrote " << samples << " samples (" << samples / args.rate_hz << " s at "
            << args.rate_hz << " Hz, " << motion_text.str() << ", heading " << args.heading_deg << " deg, seed "
            << args.seed << ") to " << output.name() << "\n";
}

}  // namespace

void addSimulateImuCommand(CLI::App& app) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate-imu", "Write simulated IMU data (nfbench-imu-1 CSV) for an IMU on a turntable at a fixed site");
  cmd->add_option("--params", args->params_path,
                  "parameter file (JSON, lab units): sensor errors, site, schedule; default: reference set");
  cmd->add_option("--duration", args->duration_s, "record length [s], (0, 86400]; default from parameters (600)");
  cmd->add_option("--rate", args->rate_hz, "sample rate [Hz], [1, 10000]; default 25");
  cmd->add_option("--out", args->out_path, "output file, '-' for stdout")->required();
  cmd->add_option("--seed", args->seed, "random seed (unsigned 64-bit); default 1");
  cmd->add_option("--profile", args->profile,
                  "table motion: static|two-position|continuous; default continuous if --rotation-rate is "
                  "given, else static");
  cmd->add_option("--rotation-rate", args->rotation_rate_deg_s,
                  "continuous table rate [deg/s], |rate| in [0.1, 360]; default from parameters (10)");
  cmd->add_option("--flip-time", args->flip_time_s,
                  "two-position: start of the 180 deg turn [s]; default from parameters (300), centred if it "
                  "does not fit");
  cmd->add_option("--flip-duration", args->flip_duration_s,
                  "two-position: duration of the turn [s], [0.1, 600]; default from parameters (18)");
  cmd->add_option("--latitude", args->latitude_deg, "site latitude [deg], [-89, 89]; default from parameters");
  cmd->add_option("--heading", args->heading_deg, "true heading of the table zero [deg], [-360, 360]; default 0");
  cmd->add_option("--tilt-pitch", args->tilt_pitch_deg, "table base pitch [deg], [-30, 30]; default 0");
  cmd->add_option("--tilt-roll", args->tilt_roll_deg, "table base roll [deg], [-30, 30]; default 0");
  cmd->add_option("--lever-arm-m", args->lever_arm_m,
                  "true lever arm X,Y,Z [m] of the accelerometers from the table axis point, body frame, each in "
                  "[-1, 1], as a plan's devices.simulation.lever_arm_m; default 0,0,0");
  cmd->add_option("--misalignment-deg", args->misalignment_deg,
                  "true misalignment X,Y,Z [deg] of the IMU from the table (small rotation vector), each in [-5, 5], "
                  "as a plan's devices.simulation.misalignment_deg; default 0,0,0");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
