#pragma once
// The nfbench CAN IMU protocol: every fact here is stated, with its reason, in
// docs/can-imu-protocol.md (section numbers below) and machine-readably in docs/nfbench-imu.dbc.
// Change the three together.
#include <cstddef>
#include <cstdint>

namespace nf::hal::can {

// §2 Bus and identifiers: classic CAN, 11-bit IDs, 8-byte payloads.
inline constexpr std::uint32_t kIdDthetaX = 0x101;  ///< angle increment, x
inline constexpr std::uint32_t kIdDthetaY = 0x102;
inline constexpr std::uint32_t kIdDthetaZ = 0x103;
inline constexpr std::uint32_t kIdDvX = 0x104;  ///< velocity increment, x
inline constexpr std::uint32_t kIdDvY = 0x105;
inline constexpr std::uint32_t kIdDvZ = 0x106;
inline constexpr std::uint32_t kIdStatus = 0x107;
/// One acceptance filter passes exactly 0x100..0x107 (0x100 is reserved, never sent).
inline constexpr std::uint32_t kFilterId = 0x100;
inline constexpr std::uint32_t kFilterMask = 0x7F8;
/// Data frames of one sample, in transmission order (frame index i has ID kIdDthetaX + i).
inline constexpr std::size_t kFramesPerSample = 6;
inline constexpr std::size_t kPayloadBytes = 8;  ///< every frame has DLC 8

// §3 Data-frame layout (Intel byte order): bits 0-31 value (int32), bits 32-47 sample counter
// (uint16), bits 48-51 reserved (sent 0, ignored), bits 52-55 rolling counter, bits 56-63 CRC.
inline constexpr std::size_t kValueByte = 0;
inline constexpr std::size_t kCounterByte = 4;
inline constexpr std::size_t kRollingByte = 6;  ///< rolling counter in the high nibble
inline constexpr unsigned kRollingShift = 4;
inline constexpr std::uint8_t kRollingModulo = 16;
inline constexpr std::size_t kCrcByte = 7;
inline constexpr unsigned kDataCounterBits = 16;

// §4 Scale factors. Angle LSB 1e-10 rad is 4.3e-4 of the reference gyro's per-sample ARW at
// 100 Hz (2.33e-7 rad); velocity LSB 1e-9 m/s is 5.1e-5 of the reference VRW's (1.96e-5 m/s).
inline constexpr double kDthetaLsb = 1e-10;  ///< [rad]
inline constexpr double kDvLsb = 1e-9;       ///< [m/s]

// §5 Status frame (1 Hz): bits 0-31 sample counter (uint32, the sample the status follows),
// bits 32-43 temperature (int12, 0.0625 degC), bits 44-51 built-in-test flags, bits 52-55 rolling
// counter, bits 56-63 CRC.
inline constexpr double kTemperatureLsbC = 0.0625;
inline constexpr unsigned kTemperatureBits = 12;
inline constexpr double kStatusPeriodS = 1.0;
inline constexpr unsigned kStatusCounterBits = 32;
/// §5.1 built-in-test flags.
enum BitFlag : std::uint16_t {
  kBitGyroFault = 1u << 0,
  kBitAccelFault = 1u << 1,
  kBitTemperatureRange = 1u << 2,
  kBitGyroSaturated = 1u << 3,  ///< an angle increment was clipped to the int32 range
  kBitAccelSaturated = 1u << 4,
  kBitSupplyVoltage = 1u << 5,
  kBitStartup = 1u << 6,  ///< sensor still settling after power-up
};

// §6 CRC-8 SAE J1850 (as AUTOSAR E2E profiles 1/2): polynomial 0x1D, init 0xFF, final XOR 0xFF,
// not reflected; check value over "123456789" is 0x4B. Computed over the ID (high byte, low byte)
// then payload bytes 0-6.
inline constexpr std::uint8_t kCrcPolynomial = 0x1D;
inline constexpr std::uint8_t kCrcInit = 0xFF;
inline constexpr std::uint8_t kCrcXorOut = 0xFF;

}  // namespace nf::hal::can
