// The device sessions through their interface: the simulated pair over the real protocol stacks
// (Modbus TCP on loopback, CAN frames over a socketpair), its per-(trial, attempt) draws, the bus
// log, and the refusals of openDeviceSession and parseSimFault.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/device_session.h"
#include "nf/core/units.h"
#include "read_samples.h"

namespace nf::bench {
namespace {

CampaignPlan simulatedPlan() {
  CampaignPlan p;
  p.name = "session test";
  p.azimuths_deg = {0.0};
  p.bench.table_heading_deg = 25.0;
  return campaignPlanFromJson(campaignPlanToJson(p));
}

TrialSpec spec(int index) {
  TrialSpec s;
  s.index = index;
  return s;
}

using test_support::readSamples;

TEST(DeviceSession, SimulatedPairDrivesTheTableOverModbusAndStreamsTheImuOverCan) {
  const CampaignPlan plan = simulatedPlan();
  const std::unique_ptr<DeviceSession> session = openDeviceSession(plan, est::Parameters::reference(), ".", false);
  session->beginTrial(spec(0), 1);
  EXPECT_TRUE(session->turntable().isConnected());
  ASSERT_TRUE(session->truthTableHeading().has_value());
  EXPECT_DOUBLE_EQ(*session->truthTableHeading(), 25.0 * units::kRadPerDeg);
  EXPECT_EQ(session->imu().sampleRate(), 100.0);

  const std::vector<est::ImuSample> first = readSamples(session->imu(), 200);
  ASSERT_EQ(first.size(), 200u);
  for (std::size_t i = 1; i < first.size(); ++i) ASSERT_EQ(first[i].seq, first[i - 1].seq + 1);
  // At rest the accelerometers see gravity, so |f| ≈ g over a sample.
  const double g = (first.back().dv / first.back().dt).norm();
  EXPECT_NEAR(g, 9.8, 0.05);

  // A commanded rate shows in the table's status once the simulated time has moved on.
  session->turntable().runAtRate(10.0 * units::kRadPerDeg);
  readSamples(session->imu(), 300);
  const hal::TurntableStatus st = session->turntable().status();
  EXPECT_NEAR(st.rate, 10.0 * units::kRadPerDeg, 1e-6);
  session->turntable().stop();
  session->endTrial();

  const std::vector<db::DeviceIdentity> ids = session->identities();
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(ids[0].role, "turntable");
  EXPECT_EQ(ids[1].role, "imu");
}

TEST(DeviceSession, EachTrialAttemptIsItsOwnDrawAndTheSameAttemptRepeatsIt) {
  const CampaignPlan plan = simulatedPlan();
  auto first_samples = [&](int index, int attempt) {
    const std::unique_ptr<DeviceSession> s = openDeviceSession(plan, est::Parameters::reference(), ".", true);
    s->beginTrial(spec(index), attempt);
    std::vector<est::ImuSample> samples = readSamples(s->imu(), 50);
    s->endTrial();
    return samples;
  };
  const std::vector<est::ImuSample> a = first_samples(3, 1);
  const std::vector<est::ImuSample> again = first_samples(3, 1);
  const std::vector<est::ImuSample> retry = first_samples(3, 2);
  const std::vector<est::ImuSample> other = first_samples(4, 1);
  ASSERT_EQ(a.size(), 50u);
  ASSERT_EQ(again.size(), 50u);
  ASSERT_EQ(retry.size(), 50u);
  ASSERT_EQ(other.size(), 50u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].dtheta, again[i].dtheta) << i;  // the same trial is the same draw (resume)
  }
  EXPECT_NE(a[10].dtheta, retry[10].dtheta);
  EXPECT_NE(a[10].dtheta, other[10].dtheta);
}

TEST(DeviceSession, BusLogHoldsTheTrialsFramesOnceAndIsTakenOnce) {
  const CampaignPlan plan = simulatedPlan();
  SessionOptions options;
  options.record_bus_log = true;
  const std::unique_ptr<DeviceSession> session =
      openDeviceSession(plan, est::Parameters::reference(), ".", true, options);
  session->beginTrial(spec(0), 1);
  ASSERT_EQ(readSamples(session->imu(), 100).size(), 100u);
  session->endTrial();
  const std::optional<db::BusLog> log = session->takeBusLog();
  ASSERT_TRUE(log.has_value());
  EXPECT_EQ(log->format, "candump-l");
  const std::string text(log->data.begin(), log->data.end());
  EXPECT_NE(text.find(" can0 "), std::string::npos);
  EXPECT_GE(std::count(text.begin(), text.end(), '\n'), 100);
  EXPECT_FALSE(session->takeBusLog().has_value());
}

TEST(DeviceSession, SimulatedImuSpeaksThePlansProfile) {
  CampaignPlan plan = simulatedPlan();
  plan.devices.imu.profile = "imu-profiles/j1939-imu.json";  // relative to the plan's directory
  const std::unique_ptr<DeviceSession> session =
      openDeviceSession(plan, est::Parameters::reference(), NF_EXAMPLES_DIR, false);
  session->beginTrial(spec(0), 1);
  const std::vector<est::ImuSample> got = readSamples(session->imu(), 200);
  ASSERT_EQ(got.size(), 200u);
  for (std::size_t i = 1; i < got.size(); ++i) ASSERT_EQ(got[i].seq, got[i - 1].seq + 1);
  // J1939's accelerations are 0.01 m/s^2 per bit: gravity over 2 s is far finer than that.
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();
  for (const auto& s : got) dv += s.dv;
  EXPECT_NEAR(dv.norm() / 2.0, 9.79, 0.01);
  EXPECT_EQ(session->imu().integrity().incomplete_samples + session->imu().integrity().unknown_frames, 0u);
  const auto ids = session->identities();
  EXPECT_TRUE(std::any_of(ids.begin(), ids.end(), [](const db::DeviceIdentity& d) {
    return d.identity.find("profile J1939") != std::string::npos;
  }));
  session->endTrial();
}

TEST(DeviceSession, AnImuProfileThatDoesNotReadOrDisagreesWithThePlanIsRefused) {
  CampaignPlan plan = simulatedPlan();
  plan.devices.imu.profile = "imu-profiles/none.json";
  try {
    openDeviceSession(plan, est::Parameters::reference(), NF_EXAMPLES_DIR, false);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("campaign.devices.imu.profile: ", 0), 0u) << e.what();
  }
  plan.devices.imu.profile = "imu-profiles/float-imu.json";  // 200 Hz, the plan 100 Hz
  try {
    openDeviceSession(plan, est::Parameters::reference(), NF_EXAMPLES_DIR, false);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "campaign.devices.imu.sample_rate_hz: 100 Hz, but the IMU profile "
              "imu-profiles/float-imu.json says 200 Hz");
  }
}

TEST(DeviceSession, RealDevicesAreRefusedWhenOnlyOneSideIsSimulated) {
  CampaignPlan plan = simulatedPlan();
  plan.devices.imu.kind = ImuKind::kSocketCan;
  plan.devices.imu.interface = "vcan-none";
  EXPECT_THROW(openDeviceSession(plan, est::Parameters::reference(), ".", false), ConfigError);
  // --sim replaces both devices.
  EXPECT_NO_THROW(openDeviceSession(plan, est::Parameters::reference(), ".", true));
}

TEST(SimFault, ParsesEachKindAndNamesTheBadPart) {
  const SimFault stall = parseSimFault("imu-stall:2:30.5:1.5");
  EXPECT_EQ(stall.kind, SimFault::Kind::kImuStall);
  EXPECT_EQ(stall.trial_index, 2);
  EXPECT_EQ(stall.at_s, 30.5);
  EXPECT_EQ(stall.duration_s, 1.5);
  EXPECT_EQ(parseSimFault("estop:0:10").kind, SimFault::Kind::kEmergencyStop);
  EXPECT_EQ(parseSimFault("turntable-drop:1:5").kind, SimFault::Kind::kTurntableDrop);
  EXPECT_EQ(parseSimFault("drive-fault:1:5").kind, SimFault::Kind::kDriveFault);
  auto message = [](const std::string& text) {
    try {
      parseSimFault(text);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("spin:0:1").find("kind 'spin'"), std::string::npos);
  EXPECT_NE(message("estop:0:-1").find("time [s] '-1'"), std::string::npos);
  EXPECT_NE(message("estop:0").find("missing time"), std::string::npos);
  EXPECT_NE(message("imu-stall:0:1").find("missing stall"), std::string::npos);
  EXPECT_NE(message("estop:0:1:2").find("expected 3 fields"), std::string::npos);
}

}  // namespace
}  // namespace nf::bench
