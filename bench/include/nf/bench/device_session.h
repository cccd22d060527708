#pragma once
// Device sessions for the campaign runner, chosen by the plan's `devices` (simulated or real; no
// #ifdef): the simulated pair is a fresh SimulatedRig per trial attempt, through the real protocol
// stacks (a libmodbus server on loopback, CAN frames over a socketpair); the real one talks to the
// lab's turntable and IMU. Both build their devices with the factory (device_factory.h).
#include <memory>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_factory.h"
#include "nf/estimation/parameters.h"

namespace nf::bench {

struct SessionOptions {
  std::vector<SimFault> sim_faults;
  bool record_bus_log = false;  ///< keep each trial's CAN traffic as a candump log (bus_log)
};

/// The simulated rig of one attempt of a trial, as the plan's bench, devices and simulation fields
/// set it (the world's site, error model, rate, table heading and tilt, the attempt's seed, the
/// speed, where the server listens, the turntable's link settings). The register and IMU profiles,
/// the driver, the faults and the bus log are the session's to add.
SimulatedRigConfig simulatedRigConfig(const CampaignPlan& plan, const est::Parameters& params, const TrialSpec& spec,
                                      int attempt);

/// Opens the session the plan asks for. `force_simulated` (nfbench run --sim) replaces both
/// devices by the simulated pair. Throws ConfigError / hal::HalError with one line.
std::unique_ptr<DeviceSession> openDeviceSession(const CampaignPlan& plan, const est::Parameters& params,
                                                 const std::string& plan_dir, bool force_simulated,
                                                 const SessionOptions& options = {});

}  // namespace nf::bench
