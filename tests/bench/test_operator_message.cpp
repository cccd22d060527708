// Hardware messages in operator words: every HAL error kind, Modbus exception code and turntable
// fault has a sentence of its own that is not the driver's text and names no register or code; the
// real driver's errors (against the simulated table, a closed port, a server that never answers)
// get the sentence their kind calls for, with what() as the detail; the same error reaching the
// translation as a trial's stop cause gets the same sentence; every stop-cause kind has its words.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <regex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/core/units.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_error.h"

namespace nf::bench {
namespace {

using hal::HalErrorKind;
using hal::TurntableFault;

constexpr HalErrorKind kAllKinds[] = {
    HalErrorKind::kConfig,   HalErrorKind::kConnection,  HalErrorKind::kTimeout, HalErrorKind::kDeviceException,
    HalErrorKind::kProtocol, HalErrorKind::kDeviceFault, HalErrorKind::kSystem};
static_assert(sizeof(kAllKinds) / sizeof(kAllKinds[0]) == 7, "a new HalErrorKind needs its sentence and this list");

constexpr TurntableFault kAllFaults[] = {TurntableFault::kNone,           TurntableFault::kWatchdog,
                                         TurntableFault::kFollowingError, TurntableFault::kEmergencyStop,
                                         TurntableFault::kDriveFault,     TurntableFault::kLimit};

// What an operator sentence must not carry: the driver's vocabulary.
void expectOperatorWords(const OperatorMessage& m, const std::string& detail) {
  SCOPED_TRACE(m.sentence);
  EXPECT_FALSE(m.sentence.empty());
  EXPECT_NE(m.sentence, detail);
  EXPECT_EQ(m.sentence.find(detail), std::string::npos);
  EXPECT_EQ(m.detail, detail);
  // No register address, exception code, errno text or hex: no digits at all.
  EXPECT_FALSE(std::regex_search(m.sentence, std::regex("[0-9]|\\(addr|errno|exception|register '")));
  EXPECT_EQ(m.oneLine(), m.sentence + " (" + detail + ")");
}

TEST(OperatorMessage, EveryHalErrorKindHasItsOwnSentenceForBothDevices) {
  const std::string detail = "modbus: write single register 'command' (addr 16, unit 1): exception 4 x";
  for (DeviceRole device : {DeviceRole::kTurntable, DeviceRole::kImu}) {
    std::set<std::string> seen;
    for (HalErrorKind kind : kAllKinds) {
      for (const char* action : {"", "move", "connect"}) {
        const OperatorMessage m = explainDeviceError(hal::HalError(kind, detail), {device, action});
        expectOperatorWords(m, detail);
        EXPECT_EQ(m.kind, kind);
        seen.insert(m.sentence);
      }
    }
    // Kinds do not share a sentence: the operator can tell a timeout from a refusal.
    EXPECT_GE(seen.size(), std::size(kAllKinds)) << (device == DeviceRole::kTurntable ? "turntable" : "imu");
  }
}

TEST(OperatorMessage, ConnectingAndLosingTheLinkAreToldApart) {
  const hal::HalError e(HalErrorKind::kConnection, "x");
  EXPECT_EQ(explainDeviceError(e, {DeviceRole::kTurntable, "connect"}).sentence,
            "cannot reach the turntable controller: check that it is on, the cable and the address");
  EXPECT_EQ(explainDeviceError(e, {DeviceRole::kTurntable, "status read"}).sentence,
            "the link to the turntable was lost during the status read: check the cable and the controller");
  EXPECT_EQ(explainDeviceError(e, {DeviceRole::kImu, "read"}).sentence,
            "the IMU link closed: the CAN adapter or the other end went away");
}

TEST(OperatorMessage, EveryModbusExceptionCodeAndEveryFaultHasItsOwnWords) {
  std::set<std::string> sentences;
  const int codes[] = {1, 2, 3, 4, 5, 6, 8, 10, 11};
  for (int code : codes) {
    const hal::modbus::ModbusError e(HalErrorKind::kDeviceException, "modbus: exception " + std::to_string(code), 6,
                                     "command", 16, 1, static_cast<std::uint8_t>(code));
    const OperatorMessage m = explainDeviceError(e, {DeviceRole::kTurntable, "move"});
    expectOperatorWords(m, e.what());
    sentences.insert(m.sentence);
  }
  EXPECT_EQ(sentences.size(), std::size(codes));
  // A code the specification does not define is still a refusal, in general words.
  const hal::modbus::ModbusError unknown(HalErrorKind::kDeviceException, "modbus: exception 77", 6, "command", 16, 1,
                                         77);
  EXPECT_EQ(explainDeviceError(unknown, {DeviceRole::kTurntable, "run"}).sentence, "the turntable refused the run");

  std::set<std::string> faults;
  for (TurntableFault f : kAllFaults) {
    const std::string s = faultSentence(f);
    EXPECT_FALSE(s.empty());
    faults.insert(s);
  }
  EXPECT_EQ(faults.size(), std::size(kAllFaults));
}

TEST(OperatorMessage, TheAlarmOfAStatusSaysWhatIsLatchedAndIsEmptyWithoutOne) {
  hal::TurntableStatus s;
  s.flags = hal::status_bit::kReady | hal::status_bit::kInPosition;
  EXPECT_EQ(alarmSentence(s), "");
  s.flags = hal::status_bit::kFault;
  s.fault = TurntableFault::kDriveFault;
  EXPECT_EQ(alarmSentence(s), "the turntable is faulted: the drive is faulted; clear the fault to move again");
  s.flags = hal::status_bit::kFault | hal::status_bit::kEstop;
  s.fault = TurntableFault::kEmergencyStop;
  EXPECT_EQ(alarmSentence(s), "the emergency stop is latched: clear the fault to move again");
}

TEST(OperatorMessage, TheImuLinksTroubleIsOneMessagePerCounterThatGrew) {
  hal::ImuIntegrity before;
  before.crc_errors = 2;
  before.samples = 100;
  hal::ImuIntegrity now = before;
  now.samples = 200;
  EXPECT_TRUE(explainImuIntegrity(before, now).empty());  // more samples is health, not trouble
  now.crc_errors = 5;
  now.dropped_samples = 1;
  now.error_frames = 1;
  const auto m = explainImuIntegrity(before, now);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].sentence,
            "the CAN bus reports errors (error frames, such as bus-off): check the cable, its termination and the bit "
            "rate");
  EXPECT_EQ(m[0].detail, "1 CAN error frame(s) (1 in all)");
  EXPECT_EQ(m[1].sentence, "the IMU's frames fail their CRC check: check the CAN cable and its termination");
  EXPECT_EQ(m[1].detail, "3 CRC error(s) (5 in all)");
  EXPECT_EQ(m[2].sentence, "the IMU's samples have gaps in their counter: samples are being lost");
  // The condition cleared: the counters stopped growing, so the next snapshot has nothing to say.
  EXPECT_TRUE(explainImuIntegrity(now, now).empty());
}

TEST(OperatorMessage, AResynchronisedNumberingSaysTheImuRestartedOrTheBusWasOff) {
  hal::ImuIntegrity before;
  before.resyncs = 1;
  before.dropped_samples = 4;
  hal::ImuIntegrity now = before;
  now.resyncs = 2;
  // A bus-off: the error frame, the resync and the outage's samples (200000) in one snapshot.
  now.error_frames = 1;
  now.dropped_samples = 200004;
  const auto m = explainImuIntegrity(before, now);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[1].sentence, "the IMU's samples have gaps in their counter: samples are being lost");
  EXPECT_EQ(m[2].sentence,
            "the IMU's sample numbering had to be re-established: the IMU restarted or the CAN bus was off, so samples "
            "are missing at that moment; check the IMU's power and the CAN cable");
  EXPECT_EQ(m[2].detail, "1 resynchronisation(s) (2 in all), 200000 sample(s) missing meanwhile");
  // An IMU restart: no samples counted missing, the detail says only the resync.
  hal::ImuIntegrity restarted = now;
  restarted.resyncs = 3;
  const auto r = explainImuIntegrity(now, restarted);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].detail, "1 resynchronisation(s) (3 in all)");
  EXPECT_TRUE(explainImuIntegrity(restarted, restarted).empty());
}

// --- the real driver's errors

SimulatedRigConfig pacedTable() {
  SimulatedRigConfig c;
  c.seed = 3;
  c.speed = 1.0;
  c.imu = false;
  c.driver = TurntableUse::kPanel;
  return c;
}

// The HalError `f` throws, explained where it was caught (a copy would slice off the ModbusError).
// `cause` is the trial's stop cause of the same error, as the procedure builds it.
struct Caught {
  HalErrorKind kind;
  std::string what;
  OperatorMessage message;
  StopCause cause;
};
template <typename F>
Caught caught(F&& f, const DeviceAction& where) {
  try {
    f();
  } catch (const hal::HalError& e) {
    return {e.kind(), e.what(), explainDeviceError(e, where),
            stopCause(FailureKind::kTurntable, DeviceRole::kTurntable, e, e.what())};
  }
  throw std::runtime_error("no HalError was thrown");
}

TEST(OperatorMessage, TheDriversRefusalOfAMoveWhileEstoppedSaysSoAndKeepsTheModbusText) {
  SimulatedRig rig(pacedTable());
  hal::Turntable& t = rig.turntable();
  t.emergencyStop();
  try {
    t.moveTo(units::kPi / 2);
    FAIL() << "a move while e-stopped was accepted";
  } catch (const std::exception& e) {
    const OperatorMessage m = explainDeviceError(e, {DeviceRole::kTurntable, "move"});
    EXPECT_EQ(m.sentence, "the turntable refused the move: the emergency stop is latched; clear the fault first");
    EXPECT_EQ(m.detail, e.what());
    EXPECT_NE(m.detail.find("exception 4"), std::string::npos) << m.detail;
    // The same error as a trial's stop cause (which does not say what was asked): the same words,
    // from the exception code and the latched fault the cause carries.
    const StopCause cause = stopCause(FailureKind::kTurntable, DeviceRole::kTurntable, e, e.what());
    EXPECT_EQ(cause.hal_error, HalErrorKind::kDeviceFault);
    EXPECT_EQ(cause.fault, TurntableFault::kEmergencyStop);
    EXPECT_EQ(explainStopCause(cause).sentence, explainDeviceError(e, {DeviceRole::kTurntable, ""}).sentence);
    EXPECT_EQ(explainStopCause(cause).detail, e.what());
  }
}

TEST(OperatorMessage, TheDriversDriveFaultNamesTheDrive) {
  SimulatedRigConfig c = pacedTable();
  c.imu = true;  // the rig fires its faults from the IMU's stream
  c.faults.push_back({SimFault::Kind::kDriveFault, 0, 0.1, 0.0});
  SimulatedRig rig(c);
  hal::Turntable& t = rig.turntable();
  for (int i = 0; i < 100 && t.status().fault != TurntableFault::kDriveFault; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_EQ(t.status().fault, TurntableFault::kDriveFault);
  const Caught e = caught([&] { t.runAtRate(0.1); }, {DeviceRole::kTurntable, "run"});
  EXPECT_EQ(e.kind, HalErrorKind::kDeviceFault);
  EXPECT_EQ(e.message.sentence, "the turntable refused the run: the drive is faulted; clear the fault first");
  EXPECT_EQ(e.message.detail, e.what);
  EXPECT_EQ(e.cause.fault, TurntableFault::kDriveFault);
  EXPECT_EQ(explainStopCause(e.cause).sentence,
            "the turntable refused the command: the drive is faulted; clear the fault first");
  EXPECT_EQ(alarmSentence(t.status()), "the turntable is faulted: the drive is faulted; clear the fault to move again");
}

TEST(OperatorMessage, AClosedPortIsUnreachableAndASilentServerTimesOut) {
  TurntableConfig config;
  config.kind = TurntableKind::kModbus;
  config.url = "tcp://127.0.0.1:1";
  config.response_timeout_ms = 200;
  auto closed = openTurntable(config, TurntableUse::kJog);
  const Caught refused = caught([&] { closed->connect(); }, {DeviceRole::kTurntable, "connect"});
  EXPECT_EQ(refused.kind, HalErrorKind::kConnection);
  EXPECT_EQ(refused.message.sentence,
            "cannot reach the turntable controller: check that it is on, the cable and the address");
  // The driver says the error ended a connect: the trial's cause says so too.
  EXPECT_EQ(refused.cause.action, "connect");
  EXPECT_EQ(explainStopCause(refused.cause).sentence, refused.message.sentence);

  // A listener that never accepts: the connection is made (the kernel's backlog), no answer comes.
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ASSERT_EQ(listen(fd, 4), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  config.url = "tcp://127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  auto silent = openTurntable(config, TurntableUse::kJog);
  silent->connect();
  const Caught timeout = caught([&] { silent->status(); }, {DeviceRole::kTurntable, "status read"});
  close(fd);
  EXPECT_EQ(timeout.kind, HalErrorKind::kTimeout);
  const OperatorMessage& m = timeout.message;
  EXPECT_EQ(m.sentence,
            "the turntable controller did not answer the status read in time: check the cable, the address and that "
            "it is on");
  EXPECT_EQ(m.detail, timeout.what);
}

TEST(OperatorMessage, TheRunnersCausesInOperatorWords) {
  const auto sentence = [](const StopCause& c) { return explainStopCause(c).sentence; };
  StopCause estop = stopCause(FailureKind::kEmergencyStop, DeviceRole::kTurntable, "emergency stop: latched");
  // A real table keeps its latch: the Hardware tab, "not connected" after a campaign's e-stop, must
  // be connected to clear it (and let go, or the campaign finds the table held).
  EXPECT_EQ(sentence(estop),
            "the emergency stop is latched and the table is stopped: on the Hardware tab connect the table, press "
            "Clear fault and disconnect, then Start resumes the campaign");
  // A simulated one is made anew by the next run: nothing to clear.
  EXPECT_EQ(explainStopCause(estop, true).sentence,
            "the emergency stop is latched and the table is stopped: Start resumes the campaign (its simulated table "
            "starts without the fault)");
  StopCause fault = stopCause(FailureKind::kTurntableFault, DeviceRole::kTurntable, "turntable fault: x");
  fault.fault = TurntableFault::kFollowingError;
  EXPECT_EQ(sentence(fault),
            "the turntable stopped the trial: the drive could not follow the commanded motion; clear the fault, then "
            "the campaign goes on");
  EXPECT_EQ(sentence(stopCause(FailureKind::kImuSilent, DeviceRole::kImu, "IMU silent for 1.0 s")),
            "the IMU stopped sending data: check its power and the CAN cable");
  StopCause closed = stopCause(FailureKind::kImu, DeviceRole::kImu, "IMU: write to socketpair: peer closed");
  closed.hal_error = HalErrorKind::kConnection;
  EXPECT_EQ(sentence(closed), "the IMU link closed: the CAN adapter or the other end went away");
  EXPECT_EQ(sentence(stopCause(FailureKind::kSamplesLost, DeviceRole::kImu, "gate missing-samples failed")),
            "the IMU lost more samples than the plan allows (gaps in its sample counter): check the CAN cable");
  EXPECT_EQ(sentence(stopCause(FailureKind::kGate, DeviceRole::kNone, "gate tilt failed: 2 deg", "tilt")),
            "the trial failed its check 'tilt'");
  // Given up waiting: the devices' last condition, said as such, the runner's line as the detail.
  StopCause gave_up = stopCause(FailureKind::kImuSilent, DeviceRole::kImu, "devices did not recover within 600 s: x");
  gave_up.unrecovered = true;
  const OperatorMessage m = explainStopCause(gave_up);
  EXPECT_EQ(m.sentence, "the devices did not recover: the IMU stopped sending data: check its power and the CAN cable");
  EXPECT_EQ(m.detail, gave_up.detail);
  // The bench's own words stay as they are, with nothing to add.
  const OperatorMessage aborted =
      explainStopCause(stopCause(FailureKind::kAborted, DeviceRole::kOperator, "aborted by the operator"));
  EXPECT_EQ(aborted.sentence, "aborted by the operator");
  EXPECT_EQ(aborted.detail, "");
  EXPECT_EQ(aborted.oneLine(), "aborted by the operator");
  const std::string refusal = "campaign.devices.imu.kind: 'simulated' needs the simulated turntable";
  EXPECT_EQ(explainStopCause(stopCause(FailureKind::kRefused, DeviceRole::kNone, refusal)).oneLine(), refusal);
}

// The switch covers every kind: each one's sentence is its own (the bench's own-words kinds are
// their detail), the detail stays the bench's line, and its stored names read back to the same
// cause. A kind added without words would give the fallback, which is the detail, and fail here.
TEST(OperatorMessage, EveryStopCauseKindHasItsOwnWordsAndItsStoredNames) {
  const std::set<FailureKind> own_words = {FailureKind::kNone, FailureKind::kTrialsPending, FailureKind::kRefused};
  std::set<std::string> seen;
  for (const auto& [kind, name] : kFailureKindNames) {
    StopCause c = stopCause(kind, DeviceRole::kTurntable, "the bench's line about " + std::string(name), "move");
    const OperatorMessage m = explainStopCause(c);
    EXPECT_FALSE(m.sentence.empty()) << name;
    if (own_words.count(kind) > 0) {
      EXPECT_EQ(m.sentence, c.detail) << name;
      EXPECT_EQ(m.detail, "") << name;
    } else {
      EXPECT_NE(m.sentence, c.detail) << name;
      EXPECT_EQ(kind == FailureKind::kAborted ? std::string() : c.detail, m.detail) << name;
      EXPECT_TRUE(seen.insert(m.sentence).second) << name << ": the same words as another kind: " << m.sentence;
    }
    EXPECT_EQ(toString(kind), name);
    for (const DeviceRole role :
         {DeviceRole::kNone, DeviceRole::kTurntable, DeviceRole::kImu, DeviceRole::kStore, DeviceRole::kOperator}) {
      for (const bool with_hal : {false, true}) {
        c.device = role;
        c.hal_error = with_hal ? std::optional<HalErrorKind>(HalErrorKind::kDeviceException) : std::nullopt;
        c.modbus_exception = with_hal ? 6 : 0;
        c.fault = with_hal ? TurntableFault::kLimit : TurntableFault::kNone;
        c.unrecovered = with_hal;
        const db::StoredStopCause stored = toStored(c);
        EXPECT_EQ(stored.kind, name);
        EXPECT_EQ(fromStored(stored), c) << name;
      }
    }
  }
  EXPECT_EQ(kFailureKindNames.size(), static_cast<std::size_t>(FailureKind::kRefused) + 1)
      << "a FailureKind without a name";
}

TEST(OperatorMessage, AStoredCauseWithAnUnknownNameIsRefusedNamingTheColumn) {
  db::StoredStopCause s = toStored(stopCause(FailureKind::kGate, DeviceRole::kNone, "x", "tilt"));
  s.kind = "gremlins";
  try {
    fromStored(s);
    FAIL() << "an unknown kind was read";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stop_kind 'gremlins' is not one of: none, gate"), std::string::npos)
        << e.what();
  }
  s = toStored(stopCause(FailureKind::kGate, DeviceRole::kNone, "x"));
  s.hal_error = "sunspots";
  EXPECT_THROW(fromStored(s), std::runtime_error);
}

}  // namespace
}  // namespace nf::bench
