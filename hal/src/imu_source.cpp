#include "nf/hal/imu_source.h"

#include <chrono>

namespace nf::hal {

double monotonicNow() {
  // steady_clock is CLOCK_MONOTONIC on Linux: it never steps, whatever NTP does to the wall.
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double ImuSource::hostNow() const {
  return monotonicNow();
}

}  // namespace nf::hal
