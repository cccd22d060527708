// Register codec against hand-computed IEEE-754 words, profile parsing with field-naming errors,
// the shipped profile files, and URL parsing.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>

#include "nf/hal/device_url.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/register_profile.h"

namespace nf::hal::modbus {
namespace {

RegisterSpec spec(RegisterType type, double scale = 1.0) {
  RegisterSpec s;
  s.name = "x";
  s.type = type;
  s.scale = scale;
  return s;
}

// 90.0f = 0x42B40000: sign 0, exponent 133, mantissa 0x340000.
TEST(RegisterCodec, Float32WordOrders) {
  const RegisterSpec f = spec(RegisterType::kFloat32);
  std::uint16_t w[2];
  encode(f, WordOrder::kABCD, 90.0, w);
  EXPECT_EQ(w[0], 0x42B4);
  EXPECT_EQ(w[1], 0x0000);
  encode(f, WordOrder::kCDAB, 90.0, w);
  EXPECT_EQ(w[0], 0x0000);
  EXPECT_EQ(w[1], 0x42B4);
  encode(f, WordOrder::kBADC, 90.0, w);
  EXPECT_EQ(w[0], 0xB442);
  EXPECT_EQ(w[1], 0x0000);
  encode(f, WordOrder::kDCBA, 90.0, w);
  EXPECT_EQ(w[0], 0x0000);
  EXPECT_EQ(w[1], 0xB442);
  // -1.5f = 0xBFC00000
  const std::uint16_t cdab[2] = {0x0000, 0xBFC0};
  EXPECT_EQ(decode(f, WordOrder::kCDAB, cdab), -1.5);
}

TEST(RegisterCodec, ScaledIntegers) {
  std::uint16_t w[2];
  encode(spec(RegisterType::kInt32, 0.001), WordOrder::kABCD, 12.345, w);  // 12345 = 0x3039
  EXPECT_EQ(w[0], 0x0000);
  EXPECT_EQ(w[1], 0x3039);
  encode(spec(RegisterType::kInt32, 0.001), WordOrder::kCDAB, -0.002, w);  // -2 = 0xFFFFFFFE
  EXPECT_EQ(w[0], 0xFFFE);
  EXPECT_EQ(w[1], 0xFFFF);
  EXPECT_DOUBLE_EQ(decode(spec(RegisterType::kInt32, 0.001), WordOrder::kCDAB, w), -0.002);
  encode(spec(RegisterType::kInt16, 0.01), WordOrder::kABCD, -3.0, w);  // -300 = 0xFED4
  EXPECT_EQ(w[0], 0xFED4);
  const std::uint16_t u32[2] = {0x0040, 0x0000};  // 0x00400000 = 2^22
  EXPECT_EQ(decode(spec(RegisterType::kUint32), WordOrder::kABCD, u32), 4194304.0);
}

TEST(RegisterCodec, ValuesThatDoNotFitNameTheRegister) {
  std::uint16_t w[2];
  RegisterSpec s = spec(RegisterType::kUint16);
  s.name = "watchdog_timeout_ms";
  try {
    encode(s, WordOrder::kABCD, 70000, w);
    FAIL() << "no error";
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
    EXPECT_STREQ(e.what(), "register 'watchdog_timeout_ms': 70000 does not fit uint16 with scale 1");
  }
  EXPECT_THROW(encode(spec(RegisterType::kInt16, 0.001), WordOrder::kABCD, 40.0, w), HalError);
  EXPECT_THROW(encode(spec(RegisterType::kFloat32), WordOrder::kABCD, std::nan(""), w), HalError);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(RegisterProfile, ShippedDefaultIsTheArchitectureMap) {
  const RegisterProfile file = RegisterProfile::load(std::string(NF_MODBUS_PROFILE_DIR) + "/default.json");
  EXPECT_EQ(file.toJson(), RegisterProfile::defaults().toJson());
  const RegisterProfile d = RegisterProfile::defaults();
  EXPECT_EQ(d.unit_id, 1);
  EXPECT_EQ(d.command.address, 0);
  EXPECT_EQ(d.target_position_deg.address, 1);
  EXPECT_EQ(d.target_rate_deg_s.address, 3);
  EXPECT_EQ(d.accel_limit_deg_s2.address, 5);
  EXPECT_EQ(d.watchdog_counter.address, 7);
  EXPECT_EQ(d.watchdog_timeout.address, 8);
  EXPECT_EQ(d.position_deg.address, 0);
  EXPECT_EQ(d.rate_deg_s.address, 2);
  EXPECT_EQ(d.status.address, 4);
  EXPECT_EQ(d.fault_code.address, 5);
  EXPECT_EQ(d.encoder_counts.address, 6);
  EXPECT_EQ(d.command_ack.address, 8);
  ASSERT_TRUE(d.latched_position_deg && d.latched_sync_counter);
  EXPECT_EQ(d.latched_position_deg->address, 9);
  EXPECT_EQ(d.latched_sync_counter->address, 11);
}

TEST(RegisterProfile, ShippedCdabExampleLoadsAndRoundTrips) {
  const RegisterProfile p = RegisterProfile::load(std::string(NF_MODBUS_PROFILE_DIR) + "/example-cdab.json");
  EXPECT_EQ(p.word_order, WordOrder::kCDAB);
  EXPECT_EQ(p.unit_id, 5);
  EXPECT_EQ(p.target_rate_deg_s.type, RegisterType::kInt32);
  EXPECT_DOUBLE_EQ(p.target_rate_deg_s.scale, 0.001);
  EXPECT_FALSE(p.latched_position_deg.has_value());
  EXPECT_EQ(RegisterProfile::fromJson(p.toJson()).toJson(), p.toJson());
}

// Each bad profile is the default map's JSON with one edit; the error names source and field.
std::string defaultWith(const std::string& from, const std::string& to) {
  std::string text = readFile(std::string(NF_MODBUS_PROFILE_DIR) + "/default.json");
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

std::string parseError(const std::string& text) {
  try {
    RegisterProfile::fromJson(text, "p.json");
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
    return e.what();
  }
  return "no error";
}

TEST(RegisterProfile, BadFieldsAreNamedOnOneLine) {
  EXPECT_EQ(parseError(defaultWith("\"status\": {\"address\": 4", "\"status\": {\"address\": 70000")),
            "p.json: input.status.address: 70000 is out of range [0, 65535]");
  EXPECT_EQ(parseError(defaultWith("\"command\": {\"address\": 0, \"type\": \"uint16\"}",
                                   "\"command\": {\"address\": 0, \"type\": \"float32\"}")),
            "p.json: holding.command.type: must be uint16 with scale 1 (a code, counter or bit field)");
  EXPECT_EQ(parseError(defaultWith("\"type\": \"float32\"}", "\"type\": \"double\"}")),
            "p.json: holding.target_position_deg.type: 'double' is not one of: uint16, int16, uint32, int32, float32");
  EXPECT_EQ(parseError(defaultWith("\"rate_deg_s\": {\"address\": 2", "\"rate_deg_s\": {\"address\": 1")),
            "p.json: input.rate_deg_s.address: 1 overlaps position_deg (0-1)");
  EXPECT_EQ(parseError(defaultWith("\"ABCD\"", "\"ACBD\"")),
            "p.json: word_order: 'ACBD' is not one of: ABCD, CDAB, BADC, DCBA");
  EXPECT_EQ(parseError(defaultWith("\"unit_id\": 1", "\"unit_id\": 248")),
            "p.json: unit_id: 248 is out of range [1, 247]");
  EXPECT_EQ(parseError(defaultWith("\"heartbeat_period_ms\": 250", "\"heartbeat_period_ms\": 600")),
            "p.json: heartbeat_period_ms: 600 must be in [1, watchdog_timeout_ms / 2 = 500]");
  EXPECT_EQ(parseError(defaultWith("\"command_ack\"", "\"command_ak\"")), "p.json: input.command_ack: missing");
  EXPECT_EQ(parseError(defaultWith(",\n    \"latched_sync_counter\": {\"address\": 11, \"type\": \"uint32\"}", "")),
            "p.json: input.latched_position_deg and input.latched_sync_counter: map both or neither");
  EXPECT_EQ(parseError(defaultWith("\"name\"", "\"nme\"")).substr(0, 24), "p.json: nme: unknown fie");
  EXPECT_EQ(parseError("{"), "p.json:1:2: invalid JSON");  // the column where the object ends unclosed
}

TEST(RegisterProfile, MissingFileIsNamed) {
  try {
    RegisterProfile::load("/nonexistent/x.json");
    FAIL();
  } catch (const HalError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/x.json: cannot read register profile: No such file or directory");
  }
}

TEST(ModbusUrl, TcpAndRtuForms) {
  const ModbusUrl t = ModbusUrl::parse("tcp://127.0.0.1:1502");
  EXPECT_EQ(t.transport, ModbusUrl::Transport::kTcp);
  EXPECT_EQ(t.host, "127.0.0.1");
  EXPECT_EQ(t.port, 1502);
  EXPECT_FALSE(t.unit.has_value());
  EXPECT_EQ(t.toString(), "tcp://127.0.0.1:1502");
  const ModbusUrl r = ModbusUrl::parse("rtu:/dev/ttyUSB0?baud=38400&parity=E&unit=7");
  EXPECT_EQ(r.transport, ModbusUrl::Transport::kRtu);
  EXPECT_EQ(r.device, "/dev/ttyUSB0");
  EXPECT_EQ(r.baud, 38400);
  EXPECT_EQ(r.parity, 'E');
  EXPECT_EQ(r.unit.value_or(0), 7);
  EXPECT_EQ(ModbusUrl::parse(r.toString()).toString(), r.toString());
}

TEST(ModbusUrl, BadPartsAreNamed) {
  auto error = [](const std::string& url) {
    try {
      ModbusUrl::parse(url);
    } catch (const HalError& e) {
      EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string forms =
      " (expected tcp://HOST[:PORT][?unit=N] or "
      "rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N])";
  EXPECT_EQ(error("udp://x:1"), "url 'udp://x:1': unknown scheme" + forms);
  EXPECT_EQ(error("tcp://h:99999"), "url 'tcp://h:99999': port '99999' is not an integer in [1, 65535]");
  EXPECT_EQ(error("rtu:/dev/x?parity=X"), "url 'rtu:/dev/x?parity=X': parity 'X' is not one of N, E, O" + forms);
  EXPECT_EQ(error("rtu:/dev/x?baud=fast"),
            "url 'rtu:/dev/x?baud=fast': baud 'fast' is not an integer in [300, 4000000]" + forms);
  EXPECT_EQ(error("tcp://h:1?baud=9600"), "url 'tcp://h:1?baud=9600': unknown query key 'baud' (known: unit)" + forms);
  EXPECT_EQ(error("rtu:?baud=9600"), "url 'rtu:?baud=9600': missing serial device" + forms);
}

}  // namespace
}  // namespace nf::hal::modbus
