#include "nf/hal/hal_error.h"
#include "nf/hal/turntable.h"

namespace nf::hal {

const char* toString(HalErrorKind kind) {
  switch (kind) {
    case HalErrorKind::kConfig:
      return "config";
    case HalErrorKind::kConnection:
      return "connection";
    case HalErrorKind::kTimeout:
      return "timeout";
    case HalErrorKind::kDeviceException:
      return "device exception";
    case HalErrorKind::kProtocol:
      return "protocol";
    case HalErrorKind::kDeviceFault:
      return "device fault";
    case HalErrorKind::kSystem:
      return "system";
  }
  return "unknown";
}

const char* toString(TurntableFault fault) {
  switch (fault) {
    case TurntableFault::kNone:
      return "none";
    case TurntableFault::kWatchdog:
      return "watchdog";
    case TurntableFault::kFollowingError:
      return "following error";
    case TurntableFault::kEmergencyStop:
      return "emergency stop";
    case TurntableFault::kDriveFault:
      return "drive fault";
    case TurntableFault::kLimit:
      return "limit";
  }
  return "unknown";
}

}  // namespace nf::hal
