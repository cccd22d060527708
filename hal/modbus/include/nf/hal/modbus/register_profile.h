#pragma once
// A turntable's Modbus register map as data (docs/turntable-modbus.md "Register map"):
// which holding / input registers carry which quantity, their types, scaling and word order, the
// unit id, and the watchdog timing. The driver (ModbusTurntable) and the simulated server
// (SimTurntableServer) both read and write registers only through a profile, so a drive with
// another map is a JSON file, not code. Format: docs/turntable-modbus.md.
//
// Engineering value = raw register value × scale, in the unit the register's name carries
// (`target_rate_deg_s` in deg/s). float32 registers usually keep scale 1; a drive that sends the
// rate as int32 milli-degrees per second says `"type": "int32", "scale": 0.001`.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace nf::hal::modbus {

enum class RegisterType { kUint16, kInt16, kUint32, kInt32, kFloat32 };
/// Order of the 16-bit words and bytes of a 32-bit value, A the most significant byte. Modbus
/// itself only fixes big-endian bytes inside one register; devices differ across registers.
enum class WordOrder { kABCD, kCDAB, kBADC, kDCBA };
enum class RegisterTable { kHolding, kInput };

const char* toString(RegisterType type);
const char* toString(WordOrder order);
const char* toString(RegisterTable table);

/// Number of 16-bit registers a value of `type` occupies.
int registerCount(RegisterType type);

struct RegisterSpec {
  std::string name;  ///< the map's name, e.g. "target_position_deg" (used in every error message)
  RegisterTable table = RegisterTable::kHolding;
  std::uint16_t address = 0;  ///< 0-based protocol address of the first register
  RegisterType type = RegisterType::kUint16;
  double scale = 1.0;  ///< engineering value per raw count

  int count() const { return registerCount(type); }
  std::uint16_t lastAddress() const { return static_cast<std::uint16_t>(address + count() - 1); }
};

/// Raw register words <-> engineering values for one register, in a profile's word order.
/// encode() throws HalError(kConfig) naming the register when the value is not finite or does not
/// fit the integer type after scaling; decode() never throws.
void encode(const RegisterSpec& spec, WordOrder order, double value, std::uint16_t* words);
double decode(const RegisterSpec& spec, WordOrder order, const std::uint16_t* words);

struct RegisterProfile {
  std::string name = "default";
  int unit_id = 1;  ///< Modbus unit (slave) id, 1..247
  WordOrder word_order = WordOrder::kABCD;
  /// Written to `watchdog_timeout_ms` while the heartbeat runs; 0 leaves the watchdog disabled.
  std::uint16_t watchdog_timeout_ms = 1000;
  /// Heartbeat write period; at most watchdog_timeout_ms / 2 (docs/turntable-modbus.md "Watchdog and heartbeat").
  std::uint16_t heartbeat_period_ms = 250;

  // Holding registers (read/write).
  RegisterSpec command;
  RegisterSpec target_position_deg;
  RegisterSpec target_rate_deg_s;
  RegisterSpec accel_limit_deg_s2;
  RegisterSpec watchdog_counter;
  RegisterSpec watchdog_timeout;  ///< register `watchdog_timeout_ms`
  // Input registers (read-only).
  RegisterSpec position_deg;
  RegisterSpec rate_deg_s;
  RegisterSpec status;
  RegisterSpec fault_code;
  RegisterSpec encoder_counts;
  RegisterSpec command_ack;
  /// The encoder latched at the IMU's sync pulse and the pulse counter (SyncLatch): optional,
  /// both or neither.
  std::optional<RegisterSpec> latched_position_deg;
  std::optional<RegisterSpec> latched_sync_counter;

  /// The default map of docs/turntable-modbus.md plus the latch registers at input 9-10 (float32) and 11-12 (uint32).
  static RegisterProfile defaults();
  /// Parse a profile; errors are one line naming the source and the field
  /// ("profile.json: input.status.address: 70000 is out of range [0, 65535]"), HalError(kConfig).
  static RegisterProfile fromJson(const std::string& text, const std::string& source = "profile");
  static RegisterProfile load(const std::string& path);
  std::string toJson() const;

  /// Every mapped register (holding first, then input, in map order).
  std::vector<const RegisterSpec*> registers() const;
  std::vector<const RegisterSpec*> registers(RegisterTable table) const;
  /// Checks types, address overlaps, unit id and watchdog timing; throws HalError(kConfig).
  void validate(const std::string& source = "profile") const;
};

}  // namespace nf::hal::modbus
