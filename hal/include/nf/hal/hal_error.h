#pragma once
// Typed device errors. Drivers convert errno / libmodbus / socket failures into these once, at the
// boundary; callers branch on kind(), show what() (one line that names the register, the frame
// field or the system call).
#include <stdexcept>
#include <string>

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

const char* toString(HalErrorKind kind);

class HalError : public std::runtime_error {
 public:
  HalError(HalErrorKind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  HalErrorKind kind() const { return kind_; }

 private:
  HalErrorKind kind_;
};

}  // namespace nf::hal
