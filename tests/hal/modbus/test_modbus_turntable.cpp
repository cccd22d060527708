// The libmodbus driver against the simulated turntable server over loopback TCP (ephemeral ports,
// so files run in parallel). Motion is checked against closed forms of the table's trapezoid
// (accel 20 deg/s^2 default, max 60 deg/s); the clock is advanced by the test thread only.
#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "modbus_error_of.h"
#include "nf/hal/modbus/modbus_error.h"
#include "sim_bench.h"

namespace nf::hal::modbus {
namespace {

using namespace testing;
constexpr double kFloatTolDeg = 1e-4;             // float32 near 360 deg: 2^-15 deg
constexpr double kCountDeg = 360.0 / (1u << 24);  // one encoder count of the default table

TEST(ModbusTurntable, MoveFollowsTheTrapezoidAndSettlesInPosition) {
  SimBench b;
  auto t = b.driver();
  t->moveTo(rad(90.0));
  b.advance(1.0);  // accelerating: rate = a t = 20 deg/s, angle = a t^2 / 2 = 10 deg
  TurntableStatus s = t->status();
  EXPECT_NEAR(deg(s.rate), 20.0, kFloatTolDeg);
  EXPECT_NEAR(deg(s.position), 10.0, kCountDeg + kFloatTolDeg);
  EXPECT_TRUE(s.has(status_bit::kMoving));
  EXPECT_FALSE(s.has(status_bit::kInPosition));
  EXPECT_EQ(s.command_ack, 1);
  b.advance(5.0);  // triangle of 2 sqrt(90/20) = 4.24 s, then 0.5 s settle
  s = t->status();
  EXPECT_NEAR(deg(s.position), 90.0, kCountDeg + kFloatTolDeg);
  EXPECT_EQ(s.rate, 0.0);
  EXPECT_TRUE(s.has(status_bit::kInPosition));
  EXPECT_TRUE(s.has(status_bit::kReady));
  EXPECT_FALSE(s.has(status_bit::kMoving));
  EXPECT_EQ(s.encoder_counts, 1u << 22);  // a quarter turn of 2^24 counts
  EXPECT_EQ(s.fault, TurntableFault::kNone);
}

TEST(ModbusTurntable, RateRampsAtTheWrittenAccelLimit) {
  SimBench b;
  auto t = b.driver();
  t->setAccelLimit(rad(10.0));
  t->runAtRate(rad(-15.0));
  b.advance(1.0);
  EXPECT_NEAR(deg(t->status().rate), -10.0, kFloatTolDeg);
  b.advance(1.0);  // ramp 1.5 s (-11.25 deg), then 0.5 s at 15 deg/s (-7.5 deg)
  const TurntableStatus s = t->status();
  EXPECT_NEAR(deg(s.rate), -15.0, kFloatTolDeg);
  EXPECT_TRUE(s.has(status_bit::kAtRate));
  EXPECT_NEAR(deg(s.position), 360.0 - 18.75, kCountDeg + kFloatTolDeg);
  EXPECT_EQ(s.command_ack, 1);  // the accel limit is a setting, not a command
}

TEST(ModbusTurntable, StopDeceleratesWithoutFault) {
  SimBench b;
  auto t = b.driver();
  t->runAtRate(rad(30.0));
  b.advance(3.0);
  t->stop();
  b.advance(0.5);
  EXPECT_NEAR(deg(t->status().rate), 20.0, kFloatTolDeg);  // 30 - 20 * 0.5
  b.advance(2.0);
  const TurntableStatus s = t->status();
  EXPECT_EQ(s.rate, 0.0);
  EXPECT_EQ(s.fault, TurntableFault::kNone);
  EXPECT_TRUE(s.has(status_bit::kReady));
  EXPECT_EQ(s.command_ack, 2);
}

TEST(ModbusTurntable, EmergencyStopLatchesUntilCleared) {
  SimBench b;
  auto t = b.driver();
  t->runAtRate(rad(30.0));
  b.advance(2.0);
  t->emergencyStop();
  TurntableStatus s = t->status();
  EXPECT_TRUE(s.has(status_bit::kEstop));
  EXPECT_TRUE(s.has(status_bit::kFault));
  EXPECT_FALSE(s.has(status_bit::kReady));
  EXPECT_EQ(s.fault, TurntableFault::kEmergencyStop);
  const ModbusError refused = modbusError([&] { t->moveTo(rad(10.0)); });
  EXPECT_EQ(refused.kind(), HalErrorKind::kDeviceFault);
  EXPECT_EQ(refused.exceptionCode(), exception_code::kServerDeviceFailure);
  EXPECT_STREQ(refused.what(),
               "modbus: write single register 'command' (addr 0, unit 1): exception 4 server device failure: "
               "refused while fault 'emergency stop' is latched (clear it first)");
  b.advance(2.0);  // brakes at 100 deg/s^2: at rest long before
  EXPECT_EQ(t->status().rate, 0.0);
  EXPECT_TRUE(t->status().has(status_bit::kEstop));  // still latched at rest
  t->clearFault();
  s = t->status();
  EXPECT_FALSE(s.has(status_bit::kEstop));
  EXPECT_EQ(s.fault, TurntableFault::kNone);
  t->moveTo(rad(10.0));
  b.advance(3.0);
  EXPECT_NEAR(deg(t->status().position), 10.0, kCountDeg + kFloatTolDeg);
}

TEST(ModbusTurntable, EmergencyStopGoesOutWhileTheWorkerIsBlocked) {
  SimBench b;
  ModbusTurntableOptions o = fastOptions();
  o.response_timeout = std::chrono::milliseconds(3000);
  auto t = b.driver(o);
  t->runAtRate(rad(30.0));
  b.advance(1.0);
  RequestFault swallow;
  swallow.function = function_code::kReadInputRegisters;
  swallow.action = FaultAction::kIgnore;
  b.server.injectFault(swallow);
  std::atomic<bool> worker_done{false};
  HalErrorKind worker_error = HalErrorKind::kSystem;
  std::thread worker([&] {
    try {
      t->status();
    } catch (const HalError& e) {
      worker_error = e.kind();
    }
    worker_done = true;
  });
  ASSERT_TRUE(waitFor([&] { return b.server.requestCount(function_code::kReadInputRegisters, 0) > 0; }));
  t->emergencyStop();
  EXPECT_TRUE(b.world.tableState().flags & status_bit::kEstop);
  EXPECT_FALSE(worker_done.load());  // the e-stop did not wait for the blocked read
  worker.join();
  EXPECT_EQ(worker_error, HalErrorKind::kTimeout);
}

TEST(ModbusTurntable, ExceptionResponsesNameFunctionRegisterAndCode) {
  SimBench b;
  auto t = b.driver();
  b.server.injectException(function_code::kReadInputRegisters, 4, exception_code::kIllegalDataAddress);
  ModbusError e = modbusError([&] { t->status(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kDeviceException);
  EXPECT_STREQ(e.what(), "modbus: read input registers 'status' (addr 4, unit 1): exception 2 illegal data address");
  EXPECT_EQ(e.registerName(), "status");
  EXPECT_EQ(e.address(), 4);
  EXPECT_EQ(e.function(), function_code::kReadInputRegisters);
  b.server.clearFaults();

  b.server.injectException(function_code::kWriteSingleRegister, 0, exception_code::kServerDeviceBusy, 1);
  e = modbusError([&] { t->stop(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kDeviceException);
  EXPECT_STREQ(e.what(), "modbus: write single register 'command' (addr 0, unit 1): exception 6 server device busy");

  // A real refusal by the device: 100 deg/s is above the table's 60 deg/s.
  e = modbusError([&] { t->runAtRate(rad(100.0)); });
  EXPECT_STREQ(e.what(), "modbus: write single register 'command' (addr 0, unit 1): exception 3 illegal data value");
  b.server.injectException(function_code::kWriteMultipleRegisters, 1, exception_code::kIllegalDataValue, 1);
  e = modbusError([&] { t->moveTo(rad(5.0)); });
  EXPECT_STREQ(e.what(),
               "modbus: write multiple registers 'target_position_deg' (addr 1-2, unit 1): exception 3 illegal data "
               "value");
  EXPECT_EQ(b.server.requestCount(function_code::kWriteSingleRegister, 0), 2u);  // the move command never went out
}

TEST(ModbusTurntable, BadValuesAreRefusedBeforeAnythingIsSent) {
  SimBench b;
  auto t = b.driver();
  EXPECT_THROW(t->moveTo(7.0), HalError);
  EXPECT_THROW(t->setAccelLimit(-1.0), HalError);
  try {
    t->moveTo(-0.1);
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
  }
  EXPECT_EQ(b.server.requestCount(function_code::kWriteMultipleRegisters, 1), 0u);
  EXPECT_EQ(b.server.requestCount(function_code::kWriteSingleRegister, 0), 0u);
}

TEST(ModbusTurntable, AnAngleJustUnderAFullTurnIsSentAsZero) {
  // float32 rounds 359.9999999999 deg to 360.0, which the table refuses (exception 3): the driver
  // sends the same direction as 0 instead.
  SimBench b;
  auto t = b.driver();
  t->moveTo(rad(90.0));
  b.advance(6.0);
  EXPECT_NO_THROW(t->moveTo(2.0 * 3.141592653589793 - 1e-12));
  EXPECT_EQ(b.server.holdingWord(1), 0x0000);
  EXPECT_EQ(b.server.holdingWord(2), 0x0000);
  b.advance(6.0);
  const TurntableStatus s = t->status();
  EXPECT_NEAR(std::remainder(deg(s.position), 360.0), 0.0, kCountDeg + kFloatTolDeg);
  EXPECT_TRUE(s.has(status_bit::kInPosition));
  EXPECT_EQ(s.fault, TurntableFault::kNone);
}

TEST(ModbusTurntable, TimeoutIsTypedAndTheNextCallReconnects) {
  SimBench b;
  auto t = b.driver();
  b.server.delayReplies(std::chrono::milliseconds(450));  // response timeout 300 ms
  const ModbusError e = modbusError([&] { t->status(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kTimeout);
  EXPECT_STREQ(e.what(),
               "modbus: read input registers 'position_deg'..'latched_sync_counter' (addr 0-12, unit 1): no reply "
               "within 300 ms");
  b.server.delayReplies(std::chrono::milliseconds(0));
  // The server answers one request at a time: let it finish the delayed one (its late reply goes
  // to the closed link) before asking again.
  std::this_thread::sleep_for(std::chrono::milliseconds(250));
  b.advance(0.1);
  EXPECT_EQ(t->status().fault, TurntableFault::kNone);  // fresh link: the late reply is not taken
}

TEST(ModbusTurntable, ReconnectsAfterTheServerDropsTheConnection) {
  SimBench b;
  auto t = b.driver();
  t->status();
  b.server.dropConnections();
  EXPECT_EQ(b.server.clientCount(), 0u);
  t->moveTo(rad(45.0));  // detects the closed socket before sending, reconnects
  b.advance(5.0);
  EXPECT_NEAR(deg(t->status().position), 45.0, kCountDeg + kFloatTolDeg);
  b.server.dropConnections();
  EXPECT_EQ(t->status().command_ack, 1);
}

TEST(ModbusTurntable, ReEstablishedLinksAreCountedButADeliberateReconnectIsNot) {
  SimBench b;
  auto t = b.driver();
  t->status();
  EXPECT_EQ(t->linkLosses(), 0u);
  b.server.dropConnections();
  t->status();  // finds the socket closed, reconnects silently
  EXPECT_EQ(t->linkLosses(), 1u);
  b.server.dropConnections();
  t->stop();
  EXPECT_EQ(t->linkLosses(), 2u);
  t->disconnect();
  t->connect();
  t->status();
  EXPECT_EQ(t->linkLosses(), 2u);
}

TEST(ModbusTurntable, AReadReconnectsOnceOnlyWhenConfigured) {
  SimBench b;
  RequestFault drop;
  drop.function = function_code::kReadInputRegisters;
  drop.action = FaultAction::kDrop;
  drop.count = 1;
  auto t = b.driver();
  b.server.injectFault(drop);
  EXPECT_EQ(t->status().fault, TurntableFault::kNone);  // dropped, reconnected, read again
  EXPECT_EQ(b.server.requestCount(function_code::kReadInputRegisters, 0), 2u);

  ModbusTurntableOptions o = fastOptions();
  o.read_reconnects = false;
  auto strict = b.driver(o);
  b.server.injectFault(drop);
  EXPECT_EQ(modbusError([&] { strict->status(); }).kind(), HalErrorKind::kConnection);
  EXPECT_EQ(b.server.requestCount(function_code::kReadInputRegisters, 0), 3u);
  EXPECT_EQ(strict->status().fault, TurntableFault::kNone);  // the next call reconnects
}

TEST(ModbusTurntable, ACommandIsNeverRetried) {
  SimBench b;
  auto t = b.driver();
  RequestFault drop;
  drop.function = function_code::kWriteSingleRegister;
  drop.address = 0;
  drop.action = FaultAction::kDrop;
  drop.count = 1;
  b.server.injectFault(drop);
  const ModbusError e = modbusError([&] { t->moveTo(rad(45.0)); });
  EXPECT_EQ(e.kind(), HalErrorKind::kConnection);
  EXPECT_EQ(e.registerName(), "command");
  EXPECT_EQ(b.server.requestCount(function_code::kWriteSingleRegister, 0), 1u);
  EXPECT_EQ(t->status().command_ack, 0);

  RequestFault ignore = drop;
  ignore.action = FaultAction::kIgnore;
  b.server.injectFault(ignore);
  EXPECT_EQ(modbusError([&] { t->stop(); }).kind(), HalErrorKind::kTimeout);
  EXPECT_EQ(b.server.requestCount(function_code::kWriteSingleRegister, 0), 2u);

  t->moveTo(rad(45.0));  // the caller's own decision to send it again
  EXPECT_EQ(b.server.requestCount(function_code::kWriteSingleRegister, 0), 3u);
  EXPECT_EQ(t->status().command_ack, 1);
}

TEST(ModbusTurntable, WatchdogStopsTheTableWhenTheHeartbeatIsLost) {
  RegisterProfile p = RegisterProfile::defaults();
  p.watchdog_timeout_ms = 100;
  p.heartbeat_period_ms = 20;
  SimBench b(p);
  auto t = b.driver();
  t->runAtRate(rad(20.0));
  b.advance(1.0);
  t->setHeartbeat(true);
  EXPECT_EQ(b.server.holdingWord(8), 100);  // armed while the heartbeat runs
  // The heartbeat's writes stop reaching the counter, as when the host hangs.
  b.server.injectException(function_code::kWriteSingleRegister, 7, exception_code::kServerDeviceFailure);
  ASSERT_TRUE(waitFor([&] { return t->status().fault != TurntableFault::kNone; }));
  const TurntableStatus s = t->status();
  EXPECT_EQ(s.fault, TurntableFault::kWatchdog);
  EXPECT_TRUE(s.has(status_bit::kFault));
  EXPECT_GT(t->heartbeatFailures(), 0u);
  EXPECT_NE(t->lastHeartbeatError().find("'watchdog_counter' (addr 7, unit 1): exception 4"), std::string::npos);
  b.advance(1.0);
  EXPECT_EQ(t->status().rate, 0.0);
  t->setHeartbeat(false);
  EXPECT_EQ(b.server.holdingWord(8), 0);
}

TEST(ModbusTurntable, HeartbeatKeepsTheWatchdogFed) {
  RegisterProfile p = RegisterProfile::defaults();
  p.watchdog_timeout_ms = 400;
  p.heartbeat_period_ms = 20;
  SimBench b(p);
  auto t = b.driver();
  t->setHeartbeat(true);
  t->runAtRate(rad(20.0));
  const std::uint16_t first = b.server.holdingWord(7);
  for (int i = 0; i < 40; ++i) {  // ~0.8 s of wall time, twice the timeout
    b.advance(0.05);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_NE(b.server.holdingWord(7), first);
  EXPECT_EQ(t->status().fault, TurntableFault::kNone);
  EXPECT_EQ(t->heartbeatFailures(), 0u);
}

TEST(ModbusTurntable, StuckEncoderFreezesThePositionNotTheRate) {
  SimBench b;
  auto t = b.driver();
  t->runAtRate(rad(10.0));
  b.advance(3.0);
  b.server.stickEncoder(true);
  const TurntableStatus before = t->status();
  b.advance(1.0);
  const TurntableStatus after = t->status();
  EXPECT_EQ(after.position, before.position);
  EXPECT_EQ(after.encoder_counts, before.encoder_counts);
  EXPECT_NEAR(deg(after.rate), 10.0, kFloatTolDeg);
  b.server.stickEncoder(false);
  b.advance(0.01);
  EXPECT_NE(t->status().position, before.position);
}

TEST(ModbusTurntable, DriveFaultRaisedAtTheScheduledVirtualTime) {
  SimBench b;
  auto t = b.driver();
  b.server.scheduleDriveFault(2.0);
  t->runAtRate(rad(10.0));
  b.advance(1.99);
  EXPECT_EQ(t->status().fault, TurntableFault::kNone);
  b.advance(0.01);
  const TurntableStatus s = t->status();
  EXPECT_EQ(s.fault, TurntableFault::kDriveFault);
  EXPECT_TRUE(s.has(status_bit::kFault));
  const ModbusError e = modbusError([&] { t->runAtRate(rad(5.0)); });
  EXPECT_EQ(e.kind(), HalErrorKind::kDeviceFault);
  EXPECT_NE(std::string(e.what()).find("fault 'drive fault' is latched"), std::string::npos);
}

TEST(ModbusTurntable, SeveralClientsAtOnce) {
  SimBench b;
  auto a = b.driver();
  auto c = b.driver();
  // Each driver: main + e-stop/heartbeat link (the server accepts asynchronously).
  EXPECT_TRUE(waitFor([&] { return b.server.clientCount() == 4u; }));
  a->moveTo(rad(30.0));
  b.advance(5.0);
  EXPECT_EQ(a->status().encoder_counts, c->status().encoder_counts);
  EXPECT_EQ(c->status().command_ack, 1);
}

int rawConnect(int port) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (s < 0 || connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    if (s >= 0) close(s);
    return -1;
  }
  return s;
}

TEST(SimTurntableServer, SlowClientsStallNeitherOtherClientsNorTheWatchdog) {
  // Regression: 8 clients sending a read request one byte every 0.4 s held the server (it
  // read each frame to its end) for everyone, and its watchdog with it: the fault came 15.7 s
  // after the controlling client died instead of after its 1 s timeout.
  RegisterProfile p = RegisterProfile::defaults();
  p.watchdog_timeout_ms = 1000;
  p.heartbeat_period_ms = 100;
  SimBench b(p);
  auto controller = b.driver();
  controller->runAtRate(rad(10.0));
  b.advance(1.0);
  controller->setHeartbeat(true);
  const unsigned char request[] = {0, 1, 0, 0, 0, 6, 1, 4, 0, 0, 0, 6};  // read input registers 0-5
  std::atomic<bool> stop{false};
  std::atomic<int> dropped{0};
  std::vector<std::thread> slow;
  for (int k = 0; k < 8; ++k) {
    slow.emplace_back([&] {
      const int fd = rawConnect(b.server.port());
      bool closed = false;
      for (unsigned char byte : request) {
        for (int i = 0; i < 40 && !stop; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
        if (stop) break;
        if (send(fd, &byte, 1, MSG_NOSIGNAL) != 1) {
          closed = true;
          break;
        }
      }
      if (!closed) {
        char c;
        struct timeval tv {
          0, 100000
        };
        setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
        const ssize_t r = recv(fd, &c, 1, 0);
        closed = r == 0 || (r < 0 && errno == ECONNRESET);  // closed for its unfinished frame
      }
      if (closed) ++dropped;
      close(fd);
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto monitor = b.driver();
  for (int i = 0; i < 4; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_NO_THROW(monitor->status());  // within the driver's 300 ms response timeout
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(300));
  }
  // The controlling host dies: its heartbeat stops (the drop is the host's, not the table's).
  const auto lost = std::chrono::steady_clock::now();
  b.server.injectFault(RequestFault{function_code::kWriteSingleRegister, 7, FaultAction::kIgnore});
  ASSERT_TRUE(
      waitFor([&] { return monitor->status().fault == TurntableFault::kWatchdog; }, std::chrono::milliseconds(10000)));
  const double after_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - lost).count();
  // The timeout counts from the last counter change, up to one heartbeat period before `lost`.
  EXPECT_GT(after_s, 0.85);
  EXPECT_LT(after_s, 1.5) << "watchdog fault " << after_s << " s after the heartbeat stopped (timeout 1 s)";
  stop = true;
  for (std::thread& t : slow) t.join();
  EXPECT_GT(dropped.load(), 0) << "no slow client was closed for its unfinished frame";
  controller.reset();
}

TEST(SimTurntableServer, ConnectionsBeyondItsClientLimitAreRefusedAndItServesOn) {
  // Regression: about 1,020 connections aborted the server (FD_SETSIZE overflow in select).
  rlimit lim{};
  getrlimit(RLIMIT_NOFILE, &lim);
  rlimit raised = lim;
  raised.rlim_cur = std::min<rlim_t>(lim.rlim_max, 4096);
  setrlimit(RLIMIT_NOFILE, &raised);
  if (raised.rlim_cur < 1200) GTEST_SKIP() << "descriptor limit " << raised.rlim_cur << " below 1,200";
  SimBench b;
  std::vector<int> fds;
  for (int i = 0; i < 1100; ++i) {
    const int fd = rawConnect(b.server.port());
    if (fd >= 0) fds.push_back(fd);
  }
  ASSERT_TRUE(waitFor([&] { return b.server.clientCount() + b.server.refusedConnections() >= fds.size(); },
                      std::chrono::milliseconds(20000)));
  EXPECT_GT(b.server.refusedConnections(), 0u);
  EXPECT_LE(b.server.clientCount(), 256u);
  for (int fd : fds) close(fd);
  ASSERT_TRUE(waitFor([&] { return b.server.clientCount() == 0u; }));
  auto t = b.driver();
  t->moveTo(rad(30.0));
  b.advance(5.0);
  EXPECT_NEAR(deg(t->status().position), 30.0, 1e-3);
  setrlimit(RLIMIT_NOFILE, &lim);
}

TEST(ModbusTurntable, DestructorAndDisconnectStopTheTable) {
  SimBench b;
  {
    auto t = b.driver();
    t->runAtRate(rad(30.0));
    b.advance(2.0);
  }
  b.advance(3.0);
  EXPECT_EQ(b.world.tableState().rate, 0.0);
  EXPECT_EQ(b.world.tableState().fault, TurntableFault::kNone);  // a stop, not an e-stop

  auto t = b.driver();
  t->runAtRate(rad(30.0));
  b.advance(2.0);
  t->disconnect();
  EXPECT_FALSE(t->isConnected());
  b.advance(3.0);
  EXPECT_EQ(b.world.tableState().rate, 0.0);
  EXPECT_EQ(modbusError([&] { t->status(); }).kind(), HalErrorKind::kConnection);
}

TEST(ModbusTurntable, LatchRegistersCarryTheSyncPulse) {
  SimBench b;
  auto t = b.driver();
  t->runAtRate(rad(12.0));
  b.advance(2.37);
  const TurntableStatus s = t->status();
  const SyncLatch truth = b.world.syncLatch();
  ASSERT_TRUE(s.latch.has_value());
  EXPECT_EQ(s.latch->sync_counter, truth.sync_counter);
  EXPECT_EQ(s.latch->sync_counter, b.world.samplesProduced() - 1);
  EXPECT_NEAR(s.latch->position, truth.position, 1e-6);
}

TEST(ModbusTurntable, CdabProfileWithScaledRate) {
  const RegisterProfile p = RegisterProfile::load(profilePath("example-cdab.json"));
  SimBench b(p);
  auto t = b.driver();
  EXPECT_EQ(t->unitId(), 5);
  t->runAtRate(rad(12.345));
  // 12345 milli-deg/s = 0x00003039, low word first.
  EXPECT_EQ(b.server.holdingWord(104), 0x3039);
  EXPECT_EQ(b.server.holdingWord(105), 0x0000);
  b.advance(2.0);
  TurntableStatus s = t->status();
  EXPECT_NEAR(deg(s.rate), 12.345, 1e-3);
  EXPECT_FALSE(s.latch.has_value());
  t->moveTo(rad(123.5));
  // 123.5f = 0x42F70000: CDAB puts 0x0000 first.
  EXPECT_EQ(b.server.holdingWord(102), 0x0000);
  EXPECT_EQ(b.server.holdingWord(103), 0x42F7);
  b.advance(15.0);
  s = t->status();
  EXPECT_NEAR(deg(s.position), 123.5, kCountDeg + kFloatTolDeg);
  EXPECT_TRUE(s.has(status_bit::kInPosition));
  EXPECT_EQ(s.command_ack, 2);
}

TEST(ModbusTurntable, WrongUnitIdIsAGatewayException) {
  const RegisterProfile p = RegisterProfile::load(profilePath("example-cdab.json"));
  SimBench b(p);
  ModbusTurntable t(b.server.url() + "?unit=1", p, fastOptions());
  t.connect();
  const ModbusError e = modbusError([&] { t.status(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kDeviceException);
  EXPECT_EQ(e.exceptionCode(), exception_code::kGatewayTargetFailed);
  EXPECT_EQ(e.unitId(), 1);
}

TEST(ModbusTurntable, RefusedConnectionAfterBackoff) {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  close(s);  // nobody listens on this port now
  const std::string url = "tcp://127.0.0.1:" + std::to_string(ntohs(a.sin_port));
  ModbusTurntable t(url, RegisterProfile::defaults(), fastOptions());
  const ModbusError e = modbusError([&] { t.connect(); });
  EXPECT_EQ(e.kind(), HalErrorKind::kConnection);
  EXPECT_EQ(std::string(e.what()), "modbus: connect " + url + " failed after 2 attempt(s): Connection refused");
  EXPECT_EQ(t.identity(), "modbus " + url + " unit 1 profile default");
}

TEST(ModbusTurntable, NotConnectedBeforeConnect) {
  SimBench b;
  ModbusTurntable t(b.server.url(), RegisterProfile::defaults(), fastOptions());
  EXPECT_FALSE(t.isConnected());
  EXPECT_EQ(modbusError([&] { t.moveTo(1.0); }).kind(), HalErrorKind::kConnection);
  EXPECT_EQ(b.server.requestCount(function_code::kWriteMultipleRegisters, 1), 0u);
}

}  // namespace
}  // namespace nf::hal::modbus
