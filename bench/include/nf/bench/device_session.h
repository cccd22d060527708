#pragma once
// Device sessions for the campaign runner, chosen by the plan's `devices` (simulated or real; no
// #ifdef): the simulated pair runs through the real protocol stacks (a libmodbus server on
// loopback, CAN frames over a socketpair), the real one talks to the lab's turntable and IMU.
#include <memory>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/estimation/parameters.h"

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
};
/// Parses "imu-stall:TRIAL:AT_S:WALL_S", "turntable-drop:TRIAL:AT_S", "estop:TRIAL:AT_S",
/// "drive-fault:TRIAL:AT_S"; throws ConfigError naming the part.
SimFault parseSimFault(const std::string& text);

struct SessionOptions {
  std::vector<SimFault> sim_faults;
  bool record_bus_log = false;  ///< keep each trial's CAN traffic as a candump log (bus_log)
};

/// Opens the session the plan asks for. `force_simulated` (nfbench run --sim) replaces both
/// devices by the simulated pair. Throws ConfigError / hal::HalError with one line.
std::unique_ptr<DeviceSession> openDeviceSession(const CampaignPlan& plan, const est::Parameters& params,
                                                 const std::string& plan_dir, bool force_simulated,
                                                 const SessionOptions& options = {});

}  // namespace nf::bench
