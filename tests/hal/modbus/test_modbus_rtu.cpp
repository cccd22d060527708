// The same driver and server over Modbus RTU on a pseudo-terminal pair (openpty): framing with
// CRC, unit addressing on a serial line, and e-stop sharing the bus.
#include <gtest/gtest.h>

#include <thread>

#include "nf/hal/modbus/modbus_error.h"
#include "sim_bench.h"

namespace nf::hal::modbus {
namespace {

using namespace testing;

struct RtuBench {
  explicit RtuBench(const RegisterProfile& p = RegisterProfile::defaults())
      : profile(p), world(worldConfig()), server(SimTurntableServer::RtuTag{}, world, p) {}
  void advance(double seconds) {
    for (long i = 0; i < std::lround(seconds * world.config().sample_rate); ++i) world.nextSample();
  }
  RegisterProfile profile;
  sim::SimWorld world;
  SimTurntableServer server;
};

TEST(ModbusRtu, MoveAndStatusOverAPty) {
  RtuBench b;
  ASSERT_EQ(b.server.url().rfind("rtu:/dev/pts/", 0), 0u) << b.server.url();
  ModbusTurntable t(b.server.url(), b.profile, fastOptions());
  t.connect();
  t.moveTo(rad(90.0));
  b.advance(1.0);
  EXPECT_NEAR(deg(t.status().rate), 20.0, 1e-4);
  b.advance(5.0);
  const TurntableStatus s = t.status();
  EXPECT_EQ(s.encoder_counts, 1u << 22);
  EXPECT_TRUE(s.has(status_bit::kInPosition));
  EXPECT_EQ(t.identity(), "modbus " + b.server.url() + " unit 1 profile default");
}

TEST(ModbusRtu, EmergencyStopAndExceptionOnTheSharedBus) {
  RtuBench b;
  ModbusTurntable t(b.server.url(), b.profile, fastOptions());
  t.connect();
  t.runAtRate(rad(30.0));
  b.advance(1.0);
  t.emergencyStop();
  EXPECT_EQ(t.status().fault, TurntableFault::kEmergencyStop);
  b.server.injectException(function_code::kReadInputRegisters, 5, exception_code::kServerDeviceBusy);
  try {
    t.status();
    FAIL();
  } catch (const ModbusError& e) {
    EXPECT_STREQ(e.what(),
                 "modbus: read input registers 'fault_code' (addr 5, unit 1): exception 6 server device busy");
  }
}

// RTU has one line: an e-stop from another thread waits for the transaction in flight (here one
// that times out), then goes out on a fresh open of the line.
TEST(ModbusRtu, EmergencyStopFromAnotherThreadWaitsForTheBusOnly) {
  RtuBench b;
  ModbusTurntable t(b.server.url(), b.profile, fastOptions());
  t.connect();
  t.runAtRate(rad(30.0));
  b.advance(1.0);
  RequestFault swallow;
  swallow.function = function_code::kReadInputRegisters;
  swallow.action = FaultAction::kIgnore;
  swallow.count = 1;
  b.server.injectFault(swallow);
  HalErrorKind worker_error = HalErrorKind::kSystem;
  std::thread worker([&] {
    try {
      t.status();
    } catch (const HalError& e) {
      worker_error = e.kind();
    }
  });
  ASSERT_TRUE(waitFor([&] { return b.server.requestCount(function_code::kReadInputRegisters, 0) > 0; }));
  t.emergencyStop();
  worker.join();
  EXPECT_EQ(worker_error, HalErrorKind::kTimeout);
  EXPECT_TRUE(b.world.tableState().flags & status_bit::kEstop);
  EXPECT_EQ(t.status().fault, TurntableFault::kEmergencyStop);
}

TEST(ModbusRtu, CdabProfileAndAnotherUnitOnTheLineStaysSilent) {
  const RegisterProfile p = RegisterProfile::load(profilePath("example-cdab.json"));
  RtuBench b(p);
  {
    ModbusTurntable t(b.server.url(), p, fastOptions());
    t.connect();
    t.runAtRate(rad(-7.5));
    b.advance(2.0);
    EXPECT_NEAR(deg(t.status().rate), -7.5, 1e-3);
  }
  // On a serial bus a request for unit 2 is for someone else: no reply, so a timeout.
  ModbusTurntable other(b.server.url() + "&unit=2", p, fastOptions());
  other.connect();
  try {
    other.status();
    FAIL();
  } catch (const ModbusError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kTimeout);
    EXPECT_EQ(e.unitId(), 2);
  }
}

}  // namespace
}  // namespace nf::hal::modbus
