// One grammar for device addresses: the campaign plan accepts exactly the Modbus URLs, SLCAN
// ports and bit rates and SocketCAN interface names that the drivers accept, because both call
// nf/hal/device_url.h. Each case is tried on both sides; a disagreement names the case.
#include <gtest/gtest.h>

#include <sys/socket.h>
#include <unistd.h>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nf/bench/campaign_plan.h"
#include "nf/hal/can/frame_io.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_turntable.h"
#include "nf/hal/modbus/register_profile.h"

namespace nf::bench {
namespace {

using nlohmann::json;

bool planAccepts(const json& devices) {
  json doc{
      {"name", "urls"}, {"azimuths_deg", {0.0}}, {"bench", {{"reference", "mean-of-trials"}}}, {"devices", devices}};
  try {
    campaignPlanFromJson(doc);
    return true;
  } catch (const ConfigError&) {
    return false;
  }
}

const std::vector<std::string> kModbusUrls = {
    "tcp://127.0.0.1:502", "tcp://plc.lab:1502", "tcp://10.0.0.7", "tcp://h:502?unit=3", "tcp://h:1?unit=247",
    "rtu:/dev/ttyUSB0", "rtu:/dev/ttyUSB0?baud=19200&parity=E&unit=7", "rtu:/dev/ttyS1?data_bits=7&stop_bits=2",
    "rtu:/dev/ttyS1?data_bits=8&stop_bits=1&baud=300", "rtu:/dev/x?baud=4000000",
    // refused
    "tcp://h:0", "tcp://h:65536", "tcp://:502", "tcp://h:-1", "tcp://h:5o2", "tcp://h:502?unit=0",
    "tcp://h:502?unit=248", "tcp://h:502?baud=9600", "tcp://h:502?", "udp://h:502", "http://x:1", "",
    "rtu:", "rtu:?baud=9600", "rtu:/dev/x?data=8", "rtu:/dev/x?stop=1", "rtu:/dev/x?data_bits=5",
    "rtu:/dev/x?stop_bits=3", "rtu:/dev/x?parity=X", "rtu:/dev/x?baud=299", "rtu:/dev/x?baud=fast", "rtu:/dev/x?unit",
    "rtu:/dev/x?speed=1"};

TEST(DeviceUrls, ThePlanAcceptsExactlyTheModbusUrlsTheDriverAccepts) {
  int accepted = 0;
  for (const std::string& url : kModbusUrls) {
    bool driver = true;
    try {
      // Constructing parses the URL and creates the libmodbus contexts; nothing is connected.
      hal::modbus::ModbusTurntable table(url, hal::modbus::RegisterProfile::defaults());
    } catch (const hal::HalError&) {
      driver = false;
    }
    // A real turntable goes with a real IMU (the plan refuses a simulated IMU without the
    // simulated table).
    const bool plan = planAccepts(
        {{"turntable", {{"kind", "modbus"}, {"url", url}}}, {"imu", {{"kind", "socketcan"}, {"interface", "can0"}}}});
    EXPECT_EQ(plan, driver) << url;
    accepted += driver ? 1 : 0;
  }
  EXPECT_EQ(accepted, 10);  // the first ten cases are good, the rest not
}

TEST(DeviceUrls, ASimulatedTurntableListensOnTcpWithPortZeroForAFreePort) {
  EXPECT_TRUE(planAccepts({{"turntable", {{"kind", "simulated"}, {"url", "tcp://127.0.0.1:0"}}}}));
  EXPECT_FALSE(planAccepts({{"turntable", {{"kind", "simulated"}, {"url", "rtu:/dev/ttyS0"}}}}));
  EXPECT_EQ(hal::ModbusUrl::parse("tcp://127.0.0.1:0", hal::UrlUse::kListen).port, 0);
  EXPECT_THROW(hal::ModbusUrl::parse("tcp://127.0.0.1:0", hal::UrlUse::kConnect), hal::HalError);
}

TEST(DeviceUrls, ThePlanAcceptsExactlyTheSlcanBitratesTheDriverAccepts) {
  for (int bitrate : {0, 5000, 10000, 20000, 33333, 50000, 100000, 125000, 250000, 500000, 800000, 1000000}) {
    int fds[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
    bool driver = true;
    try {
      hal::can::SlcanOptions o;
      o.bitrate = bitrate;
      hal::can::SlcanFrameIo io(fds[0], "test adapter", o);  // owns fds[0] from here
    } catch (const hal::HalError&) {
      driver = false;
    }
    ::close(fds[1]);
    const bool plan = planAccepts({{"imu", {{"kind", "slcan"}, {"port", "/dev/ttyACM0"}, {"bitrate", bitrate}}}});
    EXPECT_EQ(plan, driver) << bitrate;
    EXPECT_EQ(driver, hal::slcanBitrateCode(bitrate).has_value()) << bitrate;
  }
}

// One default SLCAN bit rate: a plan that gives none, the plan's config as the GUI's monitor and
// `nfbench imu` build it, and the driver left to itself all open the bus at S6, the rate the
// bench's IMU protocol is laid out for (docs/can-imu-protocol.md §8). The plan said 1 Mbit/s while
// the driver and the GUI's monitor said 500 kbit/s.
TEST(DeviceUrls, AnSlcanAdapterWithoutABitrateOpensAtTheProtocolsS6Everywhere) {
  const CampaignPlan plan = campaignPlanFromJson({{"name", "t"},
                                                  {"azimuths_deg", {0.0}},
                                                  {"bench", {{"reference", "mean-of-trials"}}},
                                                  {"devices",
                                                   {{"turntable", {{"kind", "modbus"}, {"url", "tcp://127.0.0.1:502"}}},
                                                    {"imu", {{"kind", "slcan"}, {"port", "/dev/ttyACM0"}}}}}});
  EXPECT_EQ(plan.devices.imu.bitrate, 500000);
  EXPECT_EQ(ImuConfig{}.bitrate, 500000);
  EXPECT_EQ(hal::can::SlcanOptions{}.bitrate, 500000);
  EXPECT_EQ(hal::slcanBitrateCode(500000), 6);
}

TEST(DeviceUrls, ThePlanAcceptsExactlyTheSlcanPortsAndCanInterfacesTheDriversParse) {
  for (const std::string port :
       {"/dev/ttyACM0", "tcp://127.0.0.1:5000", "ttyS0", "tcp://h", "tcp://h:0", "tcp://:5000", "udp://h:5000"}) {
    bool driver = true;
    try {
      hal::SlcanPort::parse(port);  // what openSlcan parses with before it opens anything
    } catch (const hal::HalError&) {
      driver = false;
    }
    EXPECT_EQ(planAccepts({{"imu", {{"kind", "slcan"}, {"port", port}}}}), driver) << port;
  }
  for (const std::string name :
       {"can0", "vcan0", "can-bus.1", "a23456789012345", "a234567890123456", ".", "..", "can/0", "can 0", "can:0"}) {
    bool driver = true;
    try {
      hal::checkCanInterface(name);
    } catch (const hal::HalError&) {
      driver = false;
    }
    // openSocketCan refuses the same names before it creates a socket.
    if (!driver) {
      EXPECT_THROW(hal::can::openSocketCan(name), hal::HalError) << name;
    }
    EXPECT_EQ(planAccepts({{"imu", {{"kind", "socketcan"}, {"interface", name}}}}), driver) << name;
  }
}

TEST(DeviceUrls, CanonicalModbusUrlsParseBackToThemselves) {
  for (const std::string url :
       {"tcp://h:502?unit=3", "rtu:/dev/ttyS1?baud=9600&parity=E&data_bits=7&stop_bits=2&unit=9"}) {
    const hal::ModbusUrl u = hal::ModbusUrl::parse(url);
    EXPECT_EQ(u.toString(), url);
    EXPECT_EQ(hal::ModbusUrl::parse(u.toString()).toString(), url);
  }
  EXPECT_EQ(hal::ModbusUrl::parse("tcp://h").port, 502);
  EXPECT_EQ(hal::ModbusUrl::parse("rtu:/dev/x").baud, 19200);
}

TEST(DeviceUrls, ErrorsNameTheAddressAndTheBadPart) {
  auto error = [](auto parse) {
    try {
      parse();
    } catch (const hal::HalError& e) {
      EXPECT_EQ(e.kind(), hal::HalErrorKind::kConfig);
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error([] { hal::ModbusUrl::parse("rtu:/dev/x?data_bits=5"); }).find("data_bits '5' is not one of 7, 8"),
            std::string::npos);
  EXPECT_NE(error([] { hal::ModbusUrl::parse("tcp://h:99999"); }).find("url 'tcp://h:99999': port '99999'"),
            std::string::npos);
  EXPECT_NE(error([] { hal::parseHostPort("nonsense", hal::UrlUse::kListen); }).find("expected HOST:PORT"),
            std::string::npos);
  EXPECT_NE(error([] { hal::checkSlcanBitrate(33333); }).find("SLCAN bitrate 33333: not one of 10000, 20000"),
            std::string::npos);
}

}  // namespace
}  // namespace nf::bench
