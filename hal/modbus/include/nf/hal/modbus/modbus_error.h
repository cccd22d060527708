#pragma once
// The Modbus driver's typed error: a HalError that also carries what was asked (function, register,
// address, unit) and, for an exception response, the Modbus exception code. what() is one line:
//   modbus: read input registers 'status' (addr 4, unit 1): exception 2 illegal data address
#include <cstdint>
#include <string>

#include "nf/hal/hal_error.h"
#include "nf/hal/turntable.h"

namespace nf::hal::modbus {

/// Modbus exception codes (MODBUS Application Protocol Specification V1.1b3, §7).
namespace exception_code {
inline constexpr std::uint8_t kIllegalFunction = 0x01;
inline constexpr std::uint8_t kIllegalDataAddress = 0x02;
inline constexpr std::uint8_t kIllegalDataValue = 0x03;
inline constexpr std::uint8_t kServerDeviceFailure = 0x04;
inline constexpr std::uint8_t kAcknowledge = 0x05;
inline constexpr std::uint8_t kServerDeviceBusy = 0x06;
inline constexpr std::uint8_t kMemoryParityError = 0x08;
inline constexpr std::uint8_t kGatewayPathUnavailable = 0x0A;
inline constexpr std::uint8_t kGatewayTargetFailed = 0x0B;
}  // namespace exception_code

/// Function codes used here (same specification, §6).
namespace function_code {
inline constexpr std::uint8_t kReadHoldingRegisters = 0x03;
inline constexpr std::uint8_t kReadInputRegisters = 0x04;
inline constexpr std::uint8_t kWriteSingleRegister = 0x06;
inline constexpr std::uint8_t kWriteMultipleRegisters = 0x10;
}  // namespace function_code

/// "illegal data address" etc.; "unknown exception" for codes the specification does not define.
const char* exceptionName(std::uint8_t code);
/// "read input registers" etc. for the function codes above, "function 0xNN" otherwise.
std::string functionName(std::uint8_t function);

class ModbusError : public HalError {
 public:
  ModbusError(HalErrorKind kind, const std::string& what, std::uint8_t function, std::string register_name,
              std::uint16_t address, int unit_id, std::uint8_t exception_code = 0,
              TurntableFault latched_fault = TurntableFault::kNone)
      : HalError(kind, what),
        function_(function),
        register_name_(std::move(register_name)),
        address_(address),
        unit_id_(unit_id),
        exception_code_(exception_code),
        latched_fault_(latched_fault) {}

  std::uint8_t function() const { return function_; }
  const std::string& registerName() const { return register_name_; }
  std::uint16_t address() const { return address_; }
  int unitId() const { return unit_id_; }
  /// The Modbus exception code when kind() == kDeviceException, else 0.
  std::uint8_t exceptionCode() const override { return exception_code_; }
  /// The fault the table reported when it refused a command (kind() == kDeviceFault), else kNone;
  /// the operator's message says which fault to clear (nf::bench::explainDeviceError).
  TurntableFault latchedFault() const { return latched_fault_; }
  std::uint16_t faultCode() const override { return static_cast<std::uint16_t>(latched_fault_); }
  /// The driver's connect and reconnect failures are the ones with no function code.
  bool whileConnecting() const override { return function_ == 0 && kind() == HalErrorKind::kConnection; }

 private:
  std::uint8_t function_;
  std::string register_name_;
  std::uint16_t address_;
  int unit_id_;
  std::uint8_t exception_code_;
  TurntableFault latched_fault_;
};

}  // namespace nf::hal::modbus
