#pragma once
// Typed device errors. Drivers convert errno / libmodbus / socket failures into these once, at the
// boundary; callers branch on kind(), show what() (one line that names the register, the frame
// field or the system call).
#include <cstdint>
#include <stdexcept>
#include <string>

#include "nf/core/enum_names.h"

namespace nf::hal {

enum class HalErrorKind {
  kConfig,           ///< bad profile, URL or setting (nothing was sent)
  kConnection,       ///< connect failed or the link dropped
  kTimeout,          ///< no reply within the configured timeout
  kDeviceException,  ///< the device answered with a protocol exception (Modbus exception code)
  kProtocol,         ///< a malformed or unexpected reply / frame
  kDeviceFault,      ///< the device reports a fault (drive fault, e-stop latched, watchdog)
  kSystem,           ///< an operating-system call failed (errno)
};

/// The kinds' names, read both ways: messages and the store's stop-cause columns
/// (docs/database.md "Stop causes").
inline constexpr EnumNames<HalErrorKind, 7> kHalErrorKindNames = {{{HalErrorKind::kConfig, "config"},
                                                                   {HalErrorKind::kConnection, "connection"},
                                                                   {HalErrorKind::kTimeout, "timeout"},
                                                                   {HalErrorKind::kDeviceException, "device exception"},
                                                                   {HalErrorKind::kProtocol, "protocol"},
                                                                   {HalErrorKind::kDeviceFault, "device fault"},
                                                                   {HalErrorKind::kSystem, "system"}}};
static_assert(namesAreUnique(kHalErrorKindNames));
const char* toString(HalErrorKind kind);

class HalError : public std::runtime_error {
 public:
  HalError(HalErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  HalErrorKind kind() const { return kind_; }
  // What a driver knows beyond the kind, for a caller that sees only this interface (the trial
  // procedure's stop cause; bench/stop_cause.h): a driver's error type overrides them.
  /// The device's exception code when kind() == kDeviceException (a Modbus exception), else 0.
  virtual std::uint8_t exceptionCode() const { return 0; }
  /// The fault code the device reported when it refused a command (kind() == kDeviceFault; a
  /// hal::TurntableFault's value), else 0.
  virtual std::uint16_t faultCode() const { return 0; }
  /// True when the error ended an attempt to connect (or to reconnect before a command), not a
  /// command on an open link: the operator is told the device cannot be reached.
  virtual bool whileConnecting() const { return false; }

 private:
  HalErrorKind kind_;
};

}  // namespace nf::hal
