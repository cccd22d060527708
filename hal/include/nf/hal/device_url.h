#pragma once
// The one grammar of device addresses (docs/device-urls.md): the Modbus turntable URL, HOST:PORT
// listen addresses, the SLCAN port, SLCAN bit rates and SocketCAN interface names. The drivers,
// the campaign plan, the CLI and the GUI all parse with these functions, so what one accepts the
// others accept. No I/O and no libmodbus here; errors are HalError(kConfig) with one line naming
// the address and the bad part.
#include <optional>
#include <string>

namespace nf::hal {

/// What an address is for: a client connects (port 1..65535); a server listens (port 0 picks a
/// free port).
enum class UrlUse { kConnect, kListen };

struct HostPort {
  std::string host;
  int port = 0;
};

/// `HOST:PORT` (the port is required). Throws HalError(kConfig).
HostPort parseHostPort(const std::string& text, UrlUse use);

/// Where a Modbus device is: `tcp://HOST[:PORT][?unit=N]` (port 502 when omitted) or
/// `rtu:DEVICE[?baud=N&parity=N|E|O&data_bits=7|8&stop_bits=1|2&unit=N]` (query keys optional,
/// any order). `unit` overrides the register profile's unit id. A listening (simulated) turntable
/// takes the tcp form only.
struct ModbusUrl {
  enum class Transport { kTcp, kRtu };
  static constexpr int kDefaultTcpPort = 502;  ///< Modbus/TCP's registered port
  static constexpr int kDefaultBaud = 19200;   ///< MODBUS over Serial Line v1.02 §2.5.1 default
  static constexpr int kMinBaud = 300;
  static constexpr int kMaxBaud = 4000000;
  static constexpr int kMinUnit = 1;  ///< unicast addresses (MODBUS over Serial Line §2.2)
  static constexpr int kMaxUnit = 247;

  Transport transport = Transport::kTcp;
  std::string host;            ///< tcp
  int port = kDefaultTcpPort;  ///< tcp
  std::string device;          ///< rtu, e.g. /dev/ttyUSB0
  int baud = kDefaultBaud;     ///< rtu
  char parity = 'N';           ///< rtu: N, E or O
  int data_bits = 8;           ///< rtu: 7 or 8
  int stop_bits = 1;           ///< rtu: 1 or 2
  std::optional<int> unit;

  /// Throws HalError(kConfig) naming the URL and the bad part.
  static ModbusUrl parse(const std::string& url, UrlUse use = UrlUse::kConnect);
  /// The canonical form; parse(toString()) gives the same URL back.
  std::string toString() const;
};

/// Where an SLCAN adapter is: `tcp://HOST:PORT` or a serial device path.
struct SlcanPort {
  bool tcp = false;
  HostPort address;    ///< tcp
  std::string device;  ///< serial
  static SlcanPort parse(const std::string& where);
};

/// Lawicel SLCAN "Sn" bit rates in bit/s for n = 0..8 (CAN232/CANUSB manual, command S0..S8).
inline constexpr int kSlcanBitrates[] = {10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000};
/// The bit rate an SLCAN adapter is opened at unless told otherwise (a plan's devices.imu.bitrate,
/// `nfbench imu --bitrate`): S6, the bus the bench's IMU protocol is laid out for
/// (docs/can-imu-protocol.md §1, §8), where 100 Hz of samples take 16 % of the bus.
inline constexpr int kDefaultSlcanBitrate = 500000;
/// The "Sn" code of a bit rate, or nothing when it has none.
std::optional<int> slcanBitrateCode(int bitrate);
/// Throws HalError(kConfig) "SLCAN bitrate N is not one of ..." unless the rate has a code.
void checkSlcanBitrate(int bitrate);

/// A SocketCAN network interface name as the kernel accepts it (dev_valid_name): 1..15
/// characters, not "." or "..", no '/', ':' or white space. Throws HalError(kConfig).
void checkCanInterface(const std::string& name);

}  // namespace nf::hal
