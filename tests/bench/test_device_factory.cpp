// The device factory on its own: a simulated rig serves its table to any Modbus client and streams
// its IMU over CAN, fires the faults it is given, tears down in order however its scope is left,
// and its bus log replays through openImu as the same samples; the factory's refusals are one line
// naming the field (or the URL and its bad part).
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/bench/device_factory.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/register_profile.h"
#include "read_samples.h"

namespace nf::bench {
namespace {

using test_support::readSamples;

SimulatedRigConfig rigWithDriver() {
  SimulatedRigConfig c;
  c.seed = 7;
  c.driver = TurntableUse::kTrial;
  return c;
}

// A client that is not the rig's: the jog tool's driver on the rig's server.
std::unique_ptr<hal::Turntable> otherClient(const std::string& url) {
  TurntableConfig t;
  t.kind = TurntableKind::kModbus;
  t.url = url;
  t.response_timeout_ms = 2000;
  std::unique_ptr<hal::Turntable> table = openTurntable(t, TurntableUse::kJog);
  table->connect();
  return table;
}

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "accepted";
}

TEST(SimulatedRig, ServesItsTableToAnyModbusClientAndStreamsTheImuOverCan) {
  SimulatedRig rig(rigWithDriver());
  ASSERT_EQ(rig.serverUrl().rfind("tcp://127.0.0.1:", 0), 0u) << rig.serverUrl();
  EXPECT_GT(rig.serverPort(), 0);
  EXPECT_TRUE(rig.turntable().isConnected());

  const std::vector<est::ImuSample> first = readSamples(rig.imu(), 100);
  ASSERT_EQ(first.size(), 100u);
  for (std::size_t i = 1; i < first.size(); ++i) ASSERT_EQ(first[i].seq, first[i - 1].seq + 1);
  // At rest the accelerometers see gravity: |f| = g to the sensor's noise over one sample.
  EXPECT_NEAR((first.back().dv / first.back().dt).norm(), 9.79, 0.05);

  rig.turntable().runAtRate(10.0 * units::kRadPerDeg);
  ASSERT_EQ(readSamples(rig.imu(), 300).size(), 300u);  // 3 s of IMU time: the table is at rate
  // The server's table is the world's: a second client sees the rate the rig's driver commanded.
  const hal::TurntableStatus seen = otherClient(rig.serverUrl())->status();
  EXPECT_NEAR(seen.rate, 10.0 * units::kRadPerDeg, 1e-6);
  EXPECT_FALSE(seen.has(hal::status_bit::kEstop));
  rig.turntable().stop();
}

TEST(SimulatedRig, FiresTheFaultsItIsGivenOnTheWorldsClock) {
  SimulatedRigConfig c = rigWithDriver();
  SimFault estop;
  estop.kind = SimFault::Kind::kEmergencyStop;
  estop.at_s = 1.0;
  c.faults = {estop};
  SimulatedRig rig(c);
  // At speed max the server answers where the world stands 64 samples (0.64 s) ahead of the
  // reader (the lockstep point), whatever the thread timing.
  ASSERT_EQ(readSamples(rig.imu(), 20).size(), 20u);
  EXPECT_FALSE(rig.turntable().status().has(hal::status_bit::kEstop));  // the world at 0.84 s: not yet
  ASSERT_EQ(readSamples(rig.imu(), 20).size(), 20u);
  const hal::TurntableStatus st = rig.turntable().status();  // at 1.04 s: latched
  EXPECT_TRUE(st.has(hal::status_bit::kEstop));
  EXPECT_EQ(st.fault, hal::TurntableFault::kEmergencyStop);
}

TEST(SimulatedRig, TearsDownWhenItsScopeIsLeftByAnExceptionMidRead) {
  std::string url;
  try {
    SimulatedRig rig(rigWithDriver());
    url = rig.serverUrl();
    rig.turntable().runAtRate(5.0 * units::kRadPerDeg);
    // Stop reading with the producer ahead of the reader (at speed max it then waits in the
    // world's lockstep): a teardown that joined it before switching the lockstep off would hang.
    ASSERT_EQ(readSamples(rig.imu(), 10).size(), 10u);
    throw std::runtime_error("test fails mid-way");
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "test fails mid-way");
  }
  ASSERT_FALSE(url.empty());
  // The server is gone with the rig: nothing listens on its port any more.
  try {
    otherClient(url);
    ADD_FAILURE() << "a client connected to the torn-down rig at " << url;
  } catch (const hal::HalError& e) {
    EXPECT_EQ(e.kind(), hal::HalErrorKind::kConnection) << e.what();
  }
}

TEST(SimulatedRig, ARigThatCannotStartThrowsAndLeavesTheOtherRunning) {
  SimulatedRig first(rigWithDriver());
  SimulatedRigConfig c = rigWithDriver();
  c.listen_port = first.serverPort();  // taken
  EXPECT_THROW(SimulatedRig second(c), hal::HalError);
  ASSERT_EQ(readSamples(first.imu(), 20).size(), 20u);
  EXPECT_TRUE(first.turntable().status().has(hal::status_bit::kReady));
}

TEST(SimulatedRig, ItsBusLogReplaysThroughOpenImuAsTheSameSamples) {
  SimulatedRigConfig c;
  c.serve_turntable = false;
  c.record_bus_log = true;
  std::vector<est::ImuSample> live;
  std::string log;
  {
    SimulatedRig rig(c);
    live = readSamples(rig.imu(), 120);
    log = rig.takeBusLog();
  }
  ASSERT_EQ(live.size(), 120u);
  const std::string path = ::testing::TempDir() + "device_factory_bus.log";
  {
    std::ofstream f(path);
    f << log;
  }
  ImuConfig replay;
  replay.kind = ImuKind::kCandump;
  replay.file = path;
  const std::unique_ptr<ImuLink> imu = openImu(replay);
  const std::vector<est::ImuSample> again = readSamples(*imu, 200);
  std::remove(path.c_str());
  // Every sample the reader decoded was on the bus; the last may still have been in flight.
  ASSERT_GE(again.size(), live.size());
  for (std::size_t i = 0; i < live.size(); ++i) {
    ASSERT_EQ(again[i].seq, live[i].seq) << i;
    ASSERT_EQ(again[i].dtheta, live[i].dtheta) << i;
    ASSERT_EQ(again[i].dv, live[i].dv) << i;
  }
}

TEST(DeviceFactory, TheTrialUseWritesThePlansWatchdogAndTheOthersKeepTheProfiles) {
  TurntableConfig t;
  t.watchdog_timeout_ms = 600;
  const auto trial = loadRegisterProfile(t, TurntableUse::kTrial);
  EXPECT_EQ(trial->watchdog_timeout_ms, 600);
  EXPECT_EQ(trial->heartbeat_period_ms, 250);  // the default profile's, at most 600 / 2
  const hal::modbus::RegisterProfile defaults = hal::modbus::RegisterProfile::defaults();
  for (TurntableUse use : {TurntableUse::kJog, TurntableUse::kPanel}) {
    const auto p = loadRegisterProfile(t, use);
    EXPECT_EQ(p->watchdog_timeout_ms, defaults.watchdog_timeout_ms);
    EXPECT_EQ(p->heartbeat_period_ms, defaults.heartbeat_period_ms);
  }
}

// The heartbeat must beat at least twice per watchdog period (docs/turntable-modbus.md): a plan's
// timeout that the profile's heartbeat cannot keep is refused by the same rule as a profile's own,
// naming both fields, not met by a heartbeat the plan never asked for.
TEST(DeviceFactory, APlansWatchdogTooShortForTheProfilesHeartbeatIsRefused) {
  TurntableConfig t;
  t.watchdog_timeout_ms = 400;  // the default heartbeat is 250 ms > 400 / 2
  EXPECT_EQ(messageOf([&] { loadRegisterProfile(t, TurntableUse::kTrial); }),
            "devices.turntable.watchdog_timeout_ms = 400 with register profile 'default': heartbeat_period_ms: 250 "
            "must be in [1, watchdog_timeout_ms / 2 = 200]");
  t.watchdog_timeout_ms = 500;  // exactly twice the heartbeat: accepted
  EXPECT_EQ(loadRegisterProfile(t, TurntableUse::kTrial)->heartbeat_period_ms, 250);
  t.watchdog_timeout_ms = 0;  // watchdog off: any heartbeat
  EXPECT_EQ(loadRegisterProfile(t, TurntableUse::kTrial)->watchdog_timeout_ms, 0);
  t.watchdog_timeout_ms = 400;
  EXPECT_NO_THROW(loadRegisterProfile(t, TurntableUse::kJog));  // the jog tool keeps the profile's own
}

TEST(DeviceFactory, BadAddressesAreOneLineNamingTheUrlAndThePart) {
  TurntableConfig t;
  t.kind = TurntableKind::kModbus;
  t.url = "ftp://x";
  const std::string table = messageOf([&] { openTurntable(t, TurntableUse::kPanel); });
  EXPECT_EQ(table.rfind("url 'ftp://x': unknown scheme", 0), 0u) << table;
  EXPECT_EQ(table.find('\n'), std::string::npos);

  ImuConfig imu;
  imu.kind = ImuKind::kSlcan;
  imu.port = "udp://127.0.0.1:5000";
  EXPECT_EQ(messageOf([&] { openImu(imu); }),
            "SLCAN port 'udp://127.0.0.1:5000': unknown scheme (expected tcp://HOST:PORT or a serial device)");
}

TEST(DeviceFactory, ImuConfigErrorsNameTheFieldOfThePlanOrTheOption) {
  ImuConfig imu;
  imu.kind = ImuKind::kCandump;
  imu.file = "never-opened.log";
  imu.profile = "imu-profiles/none.json";
  const std::string plan = messageOf([&] { openImu(imu, NF_EXAMPLES_DIR); });
  EXPECT_EQ(plan.rfind("campaign.devices.imu.profile: ", 0), 0u) << plan;
  ImuNames cli;
  cli.profile = "--profile";
  cli.rate = "--rate";
  cli.source = "--connect 'candump:never-opened.log'";
  const std::string option = messageOf([&] { openImu(imu, NF_EXAMPLES_DIR, cli); });
  EXPECT_EQ(option.rfind("--profile: ", 0), 0u) << option;

  imu.profile = "imu-profiles/float-imu.json";  // 200 Hz, CAN FD
  imu.sample_rate_hz = 100.0;
  EXPECT_EQ(messageOf([&] { openImu(imu, NF_EXAMPLES_DIR); }),
            "campaign.devices.imu.sample_rate_hz: 100 Hz, but the IMU profile imu-profiles/float-imu.json says 200 Hz");
  // Nor may the CLI's --rate differ: the decoder's dt and time stamps are the profile's, so another
  // rate would be half applied. Both values are named.
  EXPECT_EQ(messageOf([&] { openImu(imu, NF_EXAMPLES_DIR, cli); }),
            "--rate: 100 Hz, but the IMU profile imu-profiles/float-imu.json says 200 Hz");
  imu.sample_rate_hz = 200.0;
  EXPECT_EQ(messageOf([&] { openImu(imu, NF_EXAMPLES_DIR, cli); }),
            "--connect 'candump:never-opened.log': the profile needs CAN FD, which only socketcan carries");
  EXPECT_EQ(messageOf([&] { openImu(imu, NF_EXAMPLES_DIR); }),
            "campaign.devices.imu.kind: the profile needs CAN FD, which only socketcan carries");

  ImuConfig simulated;
  EXPECT_EQ(messageOf([&] { openImu(simulated); }),
            "campaign.devices.imu.kind: a simulated IMU needs the simulated turntable (run with --sim)");
}

}  // namespace
}  // namespace nf::bench
