#pragma once
// Records of known noise fitted by fitNoiseModel, shared by test_allan_model (one record per
// behaviour, label unit) and test_allan_model_mc (the Monte-Carlo statements, label arithmetic).
// Records from the independent generator (independent_noise.h, checked against the closed forms
// by test_independent_noise), OADEV at 10 points per decade as the acceptance runs measured, at 100 Hz. Rate
// unit deg/h: N [deg/h·√s], B [deg/h], K [deg/h/√s].
#include <cstdint>
#include <vector>

#include "independent_noise.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_fit.h"

namespace nf::est::allan::records {

using nf::testing::NoiseSpec;

struct Record {
  std::vector<Point> curve;
  ModelFit fit;
};

inline Record fitRecord(const NoiseSpec& spec, std::int64_t samples, std::uint64_t seed,
                        const ModelFitOptions& o = {}) {
  Record r;
  r.curve =
      deviation(nf::testing::generateNoise(spec, samples, seed), spec.rate_hz, perDecadeClusterSizes(samples, 10));
  ModelFitOptions options = o;
  options.num_samples = samples;
  r.fit = fitNoiseModel(r.curve, options);
  return r;
}

/// N 0.3 deg/√h, B 5 deg/h, K 20 deg/h/√h.
inline NoiseSpec memsLike() {
  return nf::testing::datasheetSpec(0.3, 5.0, 20.0);
}

/// N 0.02 deg/√h, B 0.1 deg/h, K 0.5 deg/h/√h.
inline NoiseSpec tacticalFog() {
  return nf::testing::datasheetSpec(0.02, 0.1, 0.5);
}

/// The fitted points of a record.
inline std::vector<Point> fittedRange(const Record& r) {
  return {r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.first),
          r.curve.begin() + static_cast<std::ptrdiff_t>(r.fit.last) + 1};
}

}  // namespace nf::est::allan::records
