#pragma once
// Campaign plans (docs/bench.md; docs/campaign-plan.md documents every field): a JSON
// document saying where the bench is, which devices to use, and which trials to run (azimuths ×
// repeats × algorithms) with which schedule, gates and acceptance limits.
//
// The plan is an edge of the program, so it keeps the file's lab units and names them
// (`latitude_deg`, `fine_s`); planParameters() converts to SI for estimation/.
//
// Parsing validates field by field. Every refusal is one ConfigError line naming the JSON path of
// the field and what is allowed, e.g. `campaign.azimuths_deg[2]: 400 is outside [0, 360)`, and
// unknown fields are refused with the list of known ones. A valid plan round-trips unchanged:
// campaignPlanFromJson(campaignPlanToJson(p)) == p, and a document that states every field gives
// back exactly itself from campaignPlanToJson.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "nf/bench/parameter_file.h"  // ConfigError
#include "nf/database/records.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/parameters.h"
#include "nf/hal/device_url.h"  // kDefaultSlcanBitrate

namespace nf::bench {

/// Where the reference heading of each trial comes from (docs/bench.md "Reference heading"):
/// "truth", the simulated world's table heading (simulated devices only); "surveyed", an
/// operator-entered surveyed heading of the table's zero mark; "mean-of-trials", the mean of the
/// campaign's own trials (as the paper did). The stored column's type, so nothing maps between them.
using ReferenceSource = db::ReferenceSource;

struct BenchConfig {
  double latitude_deg = 28.22;  ///< [-89, 89]; default: the reference set's site
  double height_m = 0.0;        ///< [-500, 10000]
  ReferenceSource reference = ReferenceSource::kTruth;
  /// Surveyed heading of the table's zero mark [deg, [0, 360)]; present iff reference is kSurveyed.
  std::optional<double> surveyed_heading_deg;
  /// Simulation only: true heading of the table's zero mark in the simulated world [0, 360).
  double table_heading_deg = 0.0;
  /// Simulation only: tilt of the table base, each in [-10, 10] deg.
  double tilt_pitch_deg = 0.0;
  double tilt_roll_deg = 0.0;
  bool operator==(const BenchConfig& o) const;
};

enum class TurntableKind { kSimulated, kModbus };  ///< "simulated" | "modbus"
std::string_view turntableKindName(TurntableKind kind);

struct TurntableConfig {
  TurntableKind kind = TurntableKind::kSimulated;
  /// Modbus endpoint: `tcp://HOST:PORT` or `rtu:DEVICE?baud=N&parity=N|E|O&unit=U` (query keys
  /// optional, any order: baud default 115200, parity N, unit 1). For the simulated table it is
  /// where its Modbus server listens; port 0 (the default, tcp://127.0.0.1:0) picks a free port.
  /// Required for kModbus; port 0 is refused there.
  std::string url = "tcp://127.0.0.1:0";
  std::string profile;             ///< register-map profile file; empty = profile "default"
  int response_timeout_ms = 500;   ///< per Modbus request, [1, 60000]
  int watchdog_timeout_ms = 1000;  ///< written to the table's watchdog register; 0 disables, [0, 65535]
  double move_timeout_s = 120.0;   ///< a move must reach in-position within this, (0, 3600]
  bool operator==(const TurntableConfig& o) const;
};

enum class ImuKind { kSimulated, kSocketCan, kSlcan, kCandump };  ///< "simulated"|"socketcan"|"slcan"|"candump"
std::string_view imuKindName(ImuKind kind);

struct ImuConfig {
  ImuKind kind = ImuKind::kSimulated;
  std::string interface;                    ///< socketcan only (required): network interface, e.g. "can0"
  std::string port;                         ///< slcan only (required): serial device or tcp://HOST:PORT
  int bitrate = hal::kDefaultSlcanBitrate;  ///< slcan only: CAN bit rate, one of Lawicel S0..S8 (10k..1M)
  std::string file;                         ///< candump only (required): `candump -l` log to replay
  double sample_rate_hz = 100.0;            ///< IMU output rate, [1, 10000]
  double read_timeout_s = 1.0;              ///< no sample for this long is a device error, (0, 60]
  /// How long the IMU had run when its sample counter read zero [s], [0, 1e7]: a sample's time
  /// since power-on is this plus its counter time (the rate random walk's age, which the filter's
  /// prior and the trial's prediction use). 0 for an IMU whose counter starts at power-on.
  double warmup_s = 0.0;
  /// IMU profile JSON (docs/imu-profiles.md), relative to the plan's directory: the IMU's
  /// protocol, decoded (and, simulated, encoded) through its DBC. Empty: the native protocol.
  std::string profile;
  bool operator==(const ImuConfig& o) const;
};

/// The simulated lab's timing (docs/campaign-plan.md "Timing"), in the plan's units; all zero and
/// `latch` true is the ideal lab the simulation had before (and still has by default).
struct SimTimingPlan {
  bool latch = true;                   ///< the controller has latch registers (false: as most drives)
  double request_mean_ms = 0.0;        ///< Modbus request leg, [0, 250]
  double request_jitter_ms = 0.0;      ///< its standard deviation, [0, 100): below the shortest poll period
  double response_mean_ms = 0.0;       ///< Modbus response leg, [0, 250]
  double response_jitter_ms = 0.0;     ///< [0, 100)
  double spike_probability = 0.0;      ///< per request, [0, 1]
  double spike_ms = 0.0;               ///< added to one leg of a spiking request, [0, 250]
  int rtu_baud = 0;                    ///< 0: TCP; else an RTU line at this rate, [1200, 1000000]
  double imu_clock_offset_ppm = 0.0;   ///< the IMU oscillator's rate error, [-1000, 1000]
  double imu_clock_drift_ppm_h = 0.0;  ///< its change per hour, [-1000, 1000]
  double can_latency_ms = 0.0;         ///< fixed receive delay, [0, 250]
  double can_jitter_ms = 0.0;          ///< mean extra receive delay (exponential), [0, 100)
  double burst_period_s = 0.0;         ///< a burst every this long, [0, 3600]; 0: none
  int burst_samples = 0;               ///< sample periods each burst holds back, [0, 1000]
};

// The implicit move of the json member is noexcept; bugprone-exception-escape does not see through
// its invariant assertion.
struct SimulationConfig {  // NOLINT(bugprone-exception-escape)
  std::uint64_t seed = 1;  ///< seed of the simulated world's noise
  double speed = 0.0;      ///< 0 = "max" (as fast as read); N > 0 = N × wall time, (0, 1e6]
  /// IMU error model and filter tuning, at most one of the two (neither: the reference set).
  /// The file's `site` and `schedule` sections are replaced by `bench` and the plan's durations;
  /// in the inline document they are refused (there they could only be a mistake).
  std::string parameters_file;  ///< relative paths are relative to the plan file's directory
  nlohmann::json parameters;    ///< inline parameter document (docs/parameters.md), or null
  /// The simulated IMU's true mounting (docs/campaign-plan.md "Mounting"): the accelerometers'
  /// origin from the table axis point, body frame [m], each in [-1, 1]; and the misalignment of
  /// the IMU from the table, a small rotation vector [deg], each in [-5, 5]. Not the filters' —
  /// they use `mounting`, what the lab knows.
  std::array<double, 3> lever_arm_m{};
  std::array<double, 3> misalignment_deg{};
  SimTimingPlan timing;
  bool operator==(const SimulationConfig& o) const;
};

struct DevicesConfig {
  TurntableConfig turntable;
  ImuConfig imu;
  SimulationConfig simulation;
  bool operator==(const DevicesConfig& o) const;
};

/// The range of each component of a mounting's lever arm [m] and misalignment [deg], in a plan
/// (mounting.*, devices.simulation.*) and in the CLI's options alike.
inline constexpr double kLeverArmLimitM = 1.0;
inline constexpr double kMisalignmentLimitDeg = 5.0;

/// The IMU's mounting as the lab measured it: the filters compensate the lever arm and use the
/// misalignment for the table axis (docs/theory.md §6.6). Independent of the simulated truth
/// (devices.simulation), which a real IMU does not have; zero: no compensation.
struct MountingConfig {
  std::array<double, 3> lever_arm_m{};       ///< body frame [m], each in [-1, 1]
  std::array<double, 3> misalignment_deg{};  ///< small rotation vector [deg], each in [-5, 5]
  bool operator==(const MountingConfig& o) const;
};

/// The mounting in SI, as the filters take it (est::Parameters::mounting).
est::Mounting knownMounting(const MountingConfig& mounting);

struct Durations {
  double settle_s = 10.0;  ///< after each move, before coarse alignment, [0, 3600]
  double coarse_s = 60.0;  ///< coarse (analytic) alignment, [1, 3600]
  double fine_s = 600.0;   ///< fine alignment (the Kalman filter), [1, 86400]
  bool operator==(const Durations& o) const;
};

struct TwoPositionConfig {
  double flip_time_s = 300.0;     ///< start of the 180° turn, from the start of fine alignment, [0, fine_s)
  double flip_duration_s = 18.0;  ///< [0.1, 600]; flip_time_s + flip_duration_s < fine_s
  bool operator==(const TwoPositionConfig& o) const;
};

/// Trial order (planTrials documents each rule).
enum class OrderMode { kInterleaved, kShuffled, kSequential };  ///< "interleaved"|"shuffled"|"sequential"
std::string_view orderModeName(OrderMode mode);

struct OrderConfig {
  OrderMode mode = OrderMode::kInterleaved;
  std::uint64_t seed = 1;  ///< used by kShuffled only
  bool operator==(const OrderConfig& o) const;
};

/// Checks a trial must pass before its result counts; a failed gate is retried (max_attempts).
struct Gates {
  double max_tilt_deg = 1.0;     ///< coarse-alignment tilt of the table, (0, 90]
  double noise_ratio_max = 3.0;  ///< measured gyro noise / model ARW, [1, 1000]
  int max_missing_samples = 0;   ///< IMU sequence gaps tolerated per trial, [0, 1000000]
  /// The timing's heading cost without a latch over the trial's predicted σ, [0, 10]; 0: no gate
  double max_timing_share = 0.5;
  bool operator==(const Gates& o) const;
};

/// |error| ≤ pass_deg → pass, ≤ marginal_deg → marginal, else fail. 0 < pass_deg ≤ marginal_deg ≤ 180.
struct AcceptanceLimits {
  double pass_deg = 0.0;
  double marginal_deg = 0.0;
  bool operator==(const AcceptanceLimits& o) const;
};
enum class Verdict { kPass, kMarginal, kFail };
std::string_view verdictName(Verdict verdict);  ///< "pass" | "marginal" | "fail"
Verdict judge(const AcceptanceLimits& limits, double heading_error_deg);
/// Default limits: about 2σ (pass) and 3σ (marginal) of the reference set's error budget at 600 s
/// (docs/error-budget.md): fixed 2/3, two-position 1/1.5, continuous and continuous-ext 0.2/0.3 deg.
AcceptanceLimits defaultLimits(est::Algorithm algorithm);

/// A bench id the lab store takes as a role name without quoting surprises: 1..63 letters, digits,
/// '-', '_' or '.' (the plan's bench_id and `nfbench run --bench-id` alike).
bool isBenchId(const std::string& id);

/// Who and what is tested (docs/campaign-plan.md "unit_under_test"): stored with the campaign's
/// provenance and shown in every report. Each 0..200 printable characters; empty = not given.
struct UnitUnderTest {
  std::string model;   ///< e.g. "FOG-IMU 3000"
  std::string serial;  ///< the unit's serial number
  bool operator==(const UnitUnderTest& o) const { return model == o.model && serial == o.serial; }
};

/// The most units one campaign tests at once (docs/campaign-plan.md "Several units").
inline constexpr int kMaxUnits = 8;

/// One unit of a multi-unit campaign (docs/campaign-plan.md "Several units"): who it is, how its
/// IMU is reached, how it is mounted and, simulated, how it errs. After parsing every field is
/// resolved: what the entry leaves out comes from the plan (devices.imu, mounting,
/// devices.simulation), so a unit is complete on its own. (The implicit move of the json member
/// is noexcept, as SimulationConfig's.)
struct UnitConfig {    // NOLINT(bugprone-exception-escape)
  std::string serial;  ///< required, 1..200 printable characters, unique in the plan
  std::string model;   ///< 0..200 printable characters
  /// The unit's IMU: devices.imu with the entry's `imu` fields (kind, interface, port, bitrate,
  /// file, profile, warmup_s) over it; the sample rate and read timeout are always the plan's. A
  /// simulated unit's `interface` names its simulated bus ("": the shared one); `bitrate` is its
  /// bus's bit rate for every kind (default 1 Mbit/s, SLCAN: devices.imu.bitrate).
  ImuConfig imu;
  /// Added to every CAN identifier of the unit's protocol (its profile's or the native one), so
  /// units of one model share a bus; [0, 0x1FFFFFFF], and the identifiers must stay in their format.
  std::uint32_t id_offset = 0;
  MountingConfig mounting;  ///< what the lab knows (default: the plan's `mounting`)
  /// Simulation only, each defaulting to devices.simulation's: the seed of this unit's error draws
  /// (default devices.simulation.seed + its position, so every unit draws independently and the
  /// first one as a single-unit plan does), its true mounting and its error model.
  std::uint64_t seed = 1;
  std::array<double, 3> lever_arm_m{};
  std::array<double, 3> misalignment_deg{};
  std::string parameters_file;  ///< relative to the plan's directory
  nlohmann::json parameters;    ///< inline parameter document, or null (then the plan's)
  bool operator==(const UnitConfig& o) const;
};

struct CampaignPlan {
  int version = 1;          ///< format version, only 1
  std::string name;         ///< required, 1..200 characters
  std::string description;  ///< free text
  UnitUnderTest unit_under_test;
  std::string operator_name;  ///< "operator": who ran it, 0..200 printable characters
  /// The bench in a lab of benches (docs/lab-store.md), its role name in the lab store; empty: the
  /// host name. `nfbench run --bench-id` wins over it.
  std::string bench_id;
  BenchConfig bench;
  DevicesConfig devices;
  MountingConfig mounting;
  std::vector<double> azimuths_deg;  ///< required, 1..360 values in [0, 360), no two within 1e-6
  int repeats = 1;                   ///< [1, 1000]
  std::vector<est::Algorithm> algorithms{est::kAllAlgorithms.begin(), est::kAllAlgorithms.end()};  ///< unique
  Durations durations;
  TwoPositionConfig two_position;
  double rotation_rate_deg_s = 10.0;  ///< continuous and continuous-ext, [0.1, 360]
  OrderConfig order;
  int max_attempts = 3;  ///< attempts per trial (1 = no retry), [1, 100]
  Gates gates;
  /// Per algorithm; after parsing it holds an entry for every algorithm of the plan (defaults
  /// filled in), and any extra entries the file gave.
  std::map<est::Algorithm, AcceptanceLimits> limits;
  double converge_threshold_deg = 0.1;  ///< time to converge: |error| stays ≤ this, (0, 180]
  /// Several units on the table (docs/campaign-plan.md "Several units"), 1..kMaxUnits entries;
  /// empty: the single unit of devices.imu and unit_under_test, as before there were units.
  std::vector<UnitConfig> units;
  /// The lab store to publish to after each trial, in the background (docs/lab-store.md); a
  /// postgresql:// URI without a password. Empty: no publishing while the campaign runs.
  std::string publish_to;

  bool operator==(const CampaignPlan& o) const;
  bool operator!=(const CampaignPlan& o) const { return !(*this == o); }
};

/// Parse and validate. `source` (a file name, or empty) prefixes every error message.
CampaignPlan campaignPlanFromJson(const nlohmann::json& doc, const std::string& source = "");
/// A plan as a database stores it, for reports and reprocessing: the same reader, except that a
/// control character in its text (which older plans could carry) is replaced by
/// `?` rather than refused, so an older database stays readable and its text stays inert.
CampaignPlan campaignPlanFromStoredJson(const nlohmann::json& doc, const std::string& source = "");
/// Read, parse and validate a file; also loads devices.simulation.parameters_file (relative to the
/// plan's directory) so a bad parameter file is refused now rather than at the first trial.
CampaignPlan loadCampaignPlan(const std::string& path);
/// Every field, lab units; campaignPlanFromJson reads it back equal.
nlohmann::json campaignPlanToJson(const CampaignPlan& plan);

/// The units a campaign of this plan tests, in plan order: `units`, or for a plan without them
/// the one unit of unit_under_test, devices.imu, mounting and devices.simulation.
std::vector<UnitConfig> planUnits(const CampaignPlan& plan);
/// Whether the plan has a `units` list (a multi-unit campaign, even of one entry).
inline bool hasUnits(const CampaignPlan& plan) {
  return !plan.units.empty();
}

/// The SI parameters of a trial of this plan: error model and tuning from the parameter file or
/// inline document (or the reference set), site from `bench`, schedule from the plan's durations,
/// two_position and rotation_rate_deg_s. `plan_dir` resolves a relative parameters_file.
est::Parameters planParameters(const CampaignPlan& plan, const std::string& plan_dir = ".");

/// The SI parameters of one unit's trials: planParameters with the unit's error model (its
/// parameters or parameters_file, else the plan's) and its known mounting.
est::Parameters unitParameters(const CampaignPlan& plan, const UnitConfig& unit, const std::string& plan_dir = ".");

/// One trial of the plan.
struct TrialSpec {
  int index = 0;          ///< 0-based position in the run order
  int azimuth_index = 0;  ///< into plan.azimuths_deg
  double azimuth_deg = 0.0;
  est::Algorithm algorithm = est::Algorithm::kFixed;
  int repeat = 0;  ///< 0-based
  bool operator==(const TrialSpec& o) const;
};

/// The plan's trials in run order (azimuths.size() × repeats × algorithms.size() of them).
/// - interleaved (default): for each repeat r, for each azimuth a (plan order), every algorithm
///   once, so slow drift is spread over all algorithms. The algorithm order inside the block of
///   (r, a) is the plan's list rotated left by k = (r + a) mod n_alg, so at each azimuth and in each
///   repeat every algorithm takes each position equally often (±1): none is always first.
/// - shuffled: the same repeat-major blocks (each repeat finishes before the next starts), but the
///   azimuth order within each repeat and the algorithm order within each block are random
///   permutations drawn from order.seed with est::NormalRng (Fisher-Yates on uniform()), so a seed
///   gives the same list on every platform.
/// - sequential: algorithm-major: for each algorithm, for each repeat, for each azimuth.
std::vector<TrialSpec> planTrials(const CampaignPlan& plan);

}  // namespace nf::bench
