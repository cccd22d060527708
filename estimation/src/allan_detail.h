#pragma once
// Internal to the Allan deviation (allan.cpp and the files split from it by job): the pieces one
// file computes and another uses.
#include <cstdint>
#include <string>
#include <vector>

#include "nf/estimation/allan.h"

namespace nf::est::allan::detail {

constexpr std::int64_t kMaxIdPoints = 1 << 16;  // averages used by the lag-1 ACF identification
// Riley & Greenhall call the lag-1 ACF usable from N ≈ 30, but at 32 points r1's standard error
// (≈ 1/√N = 0.18) misnames white rate noise as flicker phase often enough to matter: on a white
// record (200 000 samples, octave τ) the last two points got EDF 1294 and 490 instead of ≈ 35 and
// 17, so bounds far too narrow. 128 points (σ(r1) ≈ 0.09) keep that below one in a thousand;
// longer τ inherit the type found there.
constexpr std::int64_t kMinIdPoints = 128;

/// Throws std::invalid_argument naming the first non-finite sample.
void checkFinite(const std::vector<double>& rate);
/// "allan: cluster size m=M needs at least N samples, have H".
std::string fitMessage(std::int64_t m, std::int64_t need, std::int64_t have);

/// The noise type of frequency-type averages z (allan_noise_id.cpp), differencing at most dmax times.
NoiseType identifyFromAverages(std::vector<double> z, int dmax);
/// The averaging factor used for identification at cluster size m: at most M/kMinIdPoints.
std::int64_t identificationFactor(std::int64_t num_samples, std::int64_t m);

/// Greenhall & Riley EDF of the unmodified variance of difference order d (allan_edf.cpp).
double greenhallEdf(int alpha, int d, std::int64_t m_int, std::int64_t num_phase, bool overlapping);

}  // namespace nf::est::allan::detail
