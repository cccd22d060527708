#include "nf/hal/hal_error.h"

#include "nf/core/enum_names.h"
#include "nf/hal/turntable.h"

namespace nf::hal {

const char* toString(HalErrorKind kind) {
  static constexpr EnumNames<HalErrorKind, 7> kNames = {{{HalErrorKind::kConfig, "config"},
                                                         {HalErrorKind::kConnection, "connection"},
                                                         {HalErrorKind::kTimeout, "timeout"},
                                                         {HalErrorKind::kDeviceException, "device exception"},
                                                         {HalErrorKind::kProtocol, "protocol"},
                                                         {HalErrorKind::kDeviceFault, "device fault"},
                                                         {HalErrorKind::kSystem, "system"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, kind).data();
}

const char* toString(TurntableFault fault) {
  static constexpr EnumNames<TurntableFault, 6> kNames = {{{TurntableFault::kNone, "none"},
                                                           {TurntableFault::kWatchdog, "watchdog"},
                                                           {TurntableFault::kFollowingError, "following error"},
                                                           {TurntableFault::kEmergencyStop, "emergency stop"},
                                                           {TurntableFault::kDriveFault, "drive fault"},
                                                           {TurntableFault::kLimit, "limit"}}};
  static_assert(namesAreUnique(kNames));
  return nameOf(kNames, fault).data();
}

}  // namespace nf::hal
