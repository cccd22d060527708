#pragma once
// Reads up to n samples from an IMU source, stopping at the first read that brings none (the
// device tests' way to drive a simulated rig or session forward by IMU time).
#include <vector>

#include "nf/estimation/imu_sample.h"
#include "nf/hal/imu_source.h"

namespace nf::bench::test_support {

inline std::vector<est::ImuSample> readSamples(hal::ImuSource& imu, int n) {
  std::vector<est::ImuSample> out;
  est::ImuSample s;
  for (int i = 0; i < n; ++i) {
    if (imu.read(s, 5.0) != hal::ReadStatus::kSample) break;
    out.push_back(s);
  }
  return out;
}

}  // namespace nf::bench::test_support
