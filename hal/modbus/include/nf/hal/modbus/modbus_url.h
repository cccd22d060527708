#pragma once
// Where a Modbus device is: `tcp://HOST:PORT[?unit=N]` or `rtu:DEVICE?baud=N&parity=N|E|O&unit=N`
// (docs/turntable-modbus.md "URLs"). `unit` overrides the profile's unit id.
#include <optional>
#include <string>

namespace nf::hal::modbus {

struct ModbusUrl {
  enum class Transport { kTcp, kRtu };
  Transport transport = Transport::kTcp;
  std::string host;    ///< tcp
  int port = 502;      ///< tcp (Modbus/TCP's registered port when omitted)
  std::string device;  ///< rtu, e.g. /dev/ttyUSB0
  int baud = 19200;    ///< rtu
  char parity = 'N';   ///< rtu: N, E or O
  int data_bits = 8;
  int stop_bits = 1;
  std::optional<int> unit;

  /// Throws HalError(kConfig) with one line naming the URL and the bad part.
  static ModbusUrl parse(const std::string& url);
  std::string toString() const;
};

}  // namespace nf::hal::modbus
