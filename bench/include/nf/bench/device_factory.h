#pragma once
// Where every device of the bench is built (docs/architecture.md "Where devices are built"): the
// campaign's device sessions, `nfbench turntable`, `nfbench imu`, `nfbench sim-turntable` and the
// desktop app's hardware panel all open their turntable, their IMU and their simulated devices
// here, from the plan's config structs, so the drivers' options, the IMU profiles and the
// simulated rig's wiring exist once. Callers see only the abstract hal::Turntable and
// hal::ImuSource; the driver and simulator headers stay behind this file (the register map and
// the IMU profile are forward-declared, passed around already loaded).
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/estimation/parameters.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/sim_timing.h"
#include "nf/hal/turntable.h"

namespace nf::hal::modbus {
struct RegisterProfile;
}
namespace nf::hal::can {
struct ImuProfile;
}
namespace nf::hal::sim {
struct SimWorldConfig;
}

namespace nf::bench {

/// Faults to inject into the simulated devices (integration tests of the runner, demos). Each
/// applies to the first attempt of plan trial `trial_index`, at `at_s` seconds of IMU time after the
/// trial's start.
struct SimFault {
  enum class Kind { kImuStall, kTurntableDrop, kEmergencyStop, kDriveFault };
  Kind kind = Kind::kImuStall;
  int trial_index = 0;
  double at_s = 0.0;
  double duration_s = 0.0;  ///< kImuStall: wall seconds without frames
  int unit = 0;             ///< kImuStall with several units: whose IMU (0-based)
};
/// Parses "imu-stall:TRIAL:AT_S:WALL_S[:UNIT]" (UNIT 1-based, several units), "turntable-drop:TRIAL:AT_S",
/// "estop:TRIAL:AT_S", "drive-fault:TRIAL:AT_S"; throws ConfigError naming the part.
SimFault parseSimFault(const std::string& text);

/// What the table is opened for; each use has its own link policy.
enum class TurntableUse {
  /// A campaign's trials: the plan's watchdog is written to the table, a broken link fails the
  /// trial instead of being papered over by a reconnect (the runner recovers it), one brief
  /// connect attempt per call (the runner's suspension retries itself, and Ctrl-C must not wait
  /// for the driver's backoff).
  kTrial,
  /// `nfbench turntable`: a jog tool that leaves the table doing what it was told (no stop on
  /// close), one connect attempt, the connect timeout = the response timeout; the profile's watchdog.
  kJog,
  /// The desktop app's hardware panel: the driver's default link policy (reconnects, stop on
  /// close); the profile's watchdog.
  kPanel,
};

/// File names in configs are relative to `plan_dir` (the plan file's directory); with "" they are
/// used as given (the command line's).
///
/// The register map of `config.profile` (empty: the default map), with
/// the plan's watchdog for kTrial. Throws HalError(kConfig) naming the file and field.
std::shared_ptr<const hal::modbus::RegisterProfile> loadRegisterProfile(const TurntableConfig& config, TurntableUse use,
                                                                        const std::string& plan_dir = "");

/// A Modbus turntable driver for `config.url` (TCP or RTU), not connected: nothing is sent until
/// connect(). `profile` null: loadRegisterProfile(config, use, plan_dir). Throws HalError(kConfig)
/// for a bad URL or profile.
std::unique_ptr<hal::Turntable> openTurntable(const TurntableConfig& config, TurntableUse use,
                                              const std::string& plan_dir = "",
                                              std::shared_ptr<const hal::modbus::RegisterProfile> profile = nullptr);

/// How the IMU's config is named in errors, and the one rule in which the CLI differs from a plan.
struct ImuNames {
  std::string profile = "campaign.devices.imu.profile";
  std::string rate = "campaign.devices.imu.sample_rate_hz";
  std::string source = "campaign.devices.imu.kind";  ///< names the transport in the CAN FD refusal
  // A rate that differs from the profile's is refused in a plan and on the command line alike: the
  // profile's rate is the IMU's (dt, the counter's time stamps), so a second one could only be
  // half applied. A rate of 0 means the profile's (100 Hz without one).
};

/// The IMU profile of `config.profile` (relative to `plan_dir`), or nullptr for the native
/// protocol; checks the rate against the profile's. Throws ConfigError "<names.profile>: ..." or
/// "<names.rate>: ...".
std::shared_ptr<const hal::can::ImuProfile> loadImuProfile(const ImuConfig& config, const std::string& plan_dir = "",
                                                           const ImuNames& names = {});

/// What the screens show of a loaded IMU profile, so that ui/ and app/ need no hal/can header
/// (docs/architecture.md "Layers").
struct ImuProfileSummary {
  std::string name;
  double sample_rate_hz = 0.0;  ///< the IMU's rate, which replaces the config's
  std::string dbc_path;         ///< the DBC file the profile reads (an input of the command)
};
ImuProfileSummary describeImuProfile(const hal::can::ImuProfile& profile);

/// "48000 unknown frames: 0x0CF02A80 (16000), …" of a CAN IMU's counters (empty without any).
std::string unknownFramesSummary(const hal::ImuIntegrity& integrity);

/// An IMU opened by the factory: the ImuSource together with the transport it reads, owned as one.
class ImuLink : public hal::ImuSource {
 public:
  /// Wakes a read() blocked on the transport; any thread (a reader thread's owner stopping it).
  virtual void interrupt() = 0;
};

/// Opens the real IMU of `config` (socketcan, slcan or candump; kSimulated is refused: that one
/// lives in a SimulatedRig). `profile` null and `config.profile` set: loadImuProfile. A profile
/// whose frames need CAN FD is refused on a transport that cannot carry them. Throws ConfigError /
/// HalError with one line.
/// `id_offset` (several units on a bus): the IMU's identifiers on the bus are its protocol's plus
/// this; the receive filters pass those, and the source sees the protocol's.
std::unique_ptr<ImuLink> openImu(const ImuConfig& config, const std::string& plan_dir = "", const ImuNames& names = {},
                                 std::shared_ptr<const hal::can::ImuProfile> profile = nullptr,
                                 std::uint32_t id_offset = 0);

/// A multi-unit plan's buses (docs/campaign-plan.md "Several units"): each unit's profile loaded
/// (its sample rate must be the plan's), the identifiers of units on one bus disjoint and within
/// their format, and each shared bus's classic-CAN load (units × frames per sample × rate × 130
/// bits over its bit rate) at most kMaxBusLoad. `force_simulated` (--sim): every unit simulated.
/// Throws ConfigError with one line naming the unit's field; nothing for a plan without units.
void checkUnitBuses(const CampaignPlan& plan, const std::string& plan_dir, bool force_simulated = false);
inline constexpr double kMaxBusLoad = 0.8;
inline constexpr double kBitsPerClassicFrame = 130.0;  ///< an 8-byte classic frame with stuffing, about

/// One simulated unit of a multi-unit rig (SimulatedRigConfig::units).
struct SimulatedUnitConfig {
  est::ImuErrorModel errors = est::Parameters::reference().imu;
  std::array<double, 3> lever_arm_m{};  ///< its true mounting, as SimulatedRigConfig's
  std::array<double, 3> misalignment_deg{};
  std::uint64_t seed = 1;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile;  ///< null: the native protocol
  std::uint32_t id_offset = 0;                              ///< added to its identifiers on the bus
  std::string bus;  ///< units with the same name share one simulated bus (one socketpair)
  /// Its IMU stalls (SimFault::kImuStall; the table's faults are the rig's `faults`).
  std::vector<SimFault> faults;
};

/// The simulated devices of one world (hal/sim/), wired as the bench wires them: a libmodbus
/// server on the world's table (TCP on loopback, or RTU on a pseudo-terminal), optionally a
/// connected driver on it, and a simulated CAN IMU whose frames cross a socketpair to a
/// CanImuSource. Without the IMU a pacer thread advances the world's clock in its place.
struct SimulatedRigConfig {
  est::Site site = est::Parameters::reference().site;
  est::ImuErrorModel errors = est::Parameters::reference().imu;
  double sample_rate_hz = 100.0;
  double table_heading_deg = 0.0;  ///< the true heading of the table's zero mark (the answer)
  double tilt_pitch_deg = 0.0;
  double tilt_roll_deg = 0.0;
  /// The IMU's true mounting on the table: lever arm from the axis point, body frame [m], and
  /// misalignment as a small rotation vector of the body from the table [deg].
  std::array<double, 3> lever_arm_m{};
  std::array<double, 3> misalignment_deg{};
  std::uint64_t seed = 1;
  /// 0: as fast as the IMU is read, held in lockstep to the reader (hal/sim/sim_world.h); N > 0:
  /// N × wall time. Without the IMU only N > 0 makes sense (the pacer would spin the clock).
  double speed = 0.0;
  /// The lab's timing: latency, clocks, receive jitter, whether the controller has latch
  /// registers (hal/sim_timing.h). The default is the ideal lab.
  hal::sim::SimTimingConfig timing;

  bool serve_turntable = true;
  std::string listen_host = "127.0.0.1";
  int listen_port = 0;  ///< 0: a free port
  bool rtu = false;     ///< serve Modbus RTU on a new pseudo-terminal instead of TCP
  std::shared_ptr<const hal::modbus::RegisterProfile> register_profile;  ///< null: the default map
  /// Also open a driver of this use on the served table and connect it (its link settings from
  /// `turntable`: response timeout; kind, url and profile are the rig's).
  std::optional<TurntableUse> driver;
  TurntableConfig turntable;

  bool imu = true;
  std::shared_ptr<const hal::can::ImuProfile> imu_profile;  ///< null: the native protocol
  bool record_bus_log = false;                              ///< keep what crosses the bus as a candump log (takeBusLog)
  /// Fired in this rig (trial_index is the caller's business: pass the faults of this trial).
  std::vector<SimFault> faults;
  /// Several units on the table (docs/bench.md "Several units"): every unit, unit 0 first, which
  /// replace errors, lever_arm_m, misalignment_deg, seed and imu_profile above (unit 0's IMU is
  /// the world's own, so a unit 0 of the same seed and mounting draws as a single-unit rig does).
  /// Empty: the one IMU. Not with timing, record_bus_log or without the IMU.
  std::vector<SimulatedUnitConfig> units;
};

/// Owns the world, the Modbus server, the driver, the IMU link and the emulator or pacer thread,
/// and tears them down in the one safe order whatever way the scope is left: producer threads
/// first, then the consumer side, then the driver (it sends stop) before its server, the world last.
class SimulatedRig {
 public:
  /// Builds and starts everything; throws HalError with one line (and leaves nothing running).
  explicit SimulatedRig(const SimulatedRigConfig& config);
  ~SimulatedRig();
  SimulatedRig(const SimulatedRig&) = delete;
  SimulatedRig& operator=(const SimulatedRig&) = delete;

  /// The driver (config.driver set). Throws std::logic_error otherwise.
  hal::Turntable& turntable();
  /// The IMU as the bench reads it (at speed max, reading it moves the lockstep). Throws
  /// std::logic_error when the rig has no IMU.
  ImuLink& imu();
  /// Where the server listens: "tcp://HOST:PORT" or "rtu:/dev/pts/N".
  std::string serverUrl() const;
  std::string serverHost() const;  ///< TCP only
  int serverPort() const;          ///< TCP only: the bound port
  /// The candump log of the bus since the last call (record_bus_log), "" otherwise.
  std::string takeBusLog();
  /// Several units: how many IMUs (1 without units), unit `unit`'s IMU (imu() is unit 0's), and
  /// the end of a unit's reading: from then on its reads no longer move the world's lockstep.
  int imuCount() const;
  ImuLink& imu(int unit);
  void unitDone(int unit);

 private:
  struct Parts;
  std::unique_ptr<Parts> parts_;
  static void startUnits(Parts& p, const SimulatedRigConfig& config, const hal::sim::SimWorldConfig& world,
                         std::uint64_t lockstep_window);
};

/// The plan's devices.simulation.timing in SI, for SimulatedRigConfig::timing.
hal::sim::SimTimingConfig simulatedTiming(const SimTimingPlan& plan);

/// True when the campaign runs on the simulated rig: --sim (`force_simulated`), or both devices
/// of the plan simulated.
bool runsSimulated(const CampaignPlan& plan, bool force_simulated);

}  // namespace nf::bench
