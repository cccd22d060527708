// Overlapping Allan deviation with confidence intervals: the phase sums in compensated arithmetic
// over one split-phase layout, and the curve's points. The noise identification is
// allan_noise_id.cpp, the equivalent degrees of freedom allan_edf.cpp, the cluster sizes
// allan_taus.cpp.
#include "nf/estimation/allan.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <sys/mman.h>

#include "allan_detail.h"
#include "nf/estimation/statistics.h"

// Numerics (why it is done this way):
//  * Rate random walk data of 1e7 samples has a phase θ_j ~ N^1.5 σ while the second differences
//    at m = 1 are ~σ: a double phase array loses ~8 digits to cancellation, a long double one ~5.
//    The phase is therefore accumulated in double-double (error-free TwoSum) and stored *split*:
//    hi_j = θ_j rounded to a multiple of a power of two q chosen so that |θ|/q < 2^50, and
//    lo_j = θ_j − hi_j (|lo| ≤ q/2). Sums of ±hi with small integer weights are then exact
//    integers·q, so a second (third) difference is exact in its hi part and carries only the
//    rounding of the tiny lo part: relative error ~1e-16 whatever N, offset or noise type.
//  * Memory: hi + lo = 2 doubles per phase point. The overlapping estimators keep only a ring of
//    order·m_max + one block of them (filled as the sweep advances; ~35 MB for 1e7 samples at
//    m ≤ M/9) plus ≤ 65536 averages per distinct identification factor; the non-overlapping
//    Allan variance keeps the whole phase (twice the input).
//  * Speed: the per-τ sums are memory bound if each τ streams the whole array (110 τ × 160 MB).
//    All cluster sizes are instead swept together, block by block of the leading index, so the
//    trailing windows (j+m, j) are still in cache from when they were the leading window; the
//    inner loop is branch-free and vectorized (AVX-512/AVX2 clones picked at run time).
//  * The phase origin: θ is accumulated from y − y_0 (exact in double-double); second and third
//    differences do not see a constant rate, and a large bias no longer inflates |θ|.

namespace nf::est::allan {
namespace {

using namespace detail;

constexpr std::int64_t kBlock = 4096;  // leading-index block of the sweep (L2-sized)

// First touch of fresh pages dominates on VMs (measured ~0.45 s for the 160 MB of a 1e7-sample
// phase with 4 KiB pages, ~0.3 s with transparent huge pages): ask for huge pages.
struct FreeDeleter {
  void operator()(double* p) const { std::free(p); }
};
using Buffer = std::unique_ptr<double[], FreeDeleter>;

Buffer allocateBuffer(std::size_t count) {
  constexpr std::size_t kHuge = std::size_t{2} << 20;
  const std::size_t bytes = (count * sizeof(double) + kHuge - 1) / kHuge * kHuge;
  auto* p = static_cast<double*>(std::aligned_alloc(kHuge, bytes));
  if (p == nullptr) throw std::bad_alloc();
#ifdef MADV_HUGEPAGE
  madvise(p, bytes, MADV_HUGEPAGE);  // advisory; failure only costs speed
#endif
  return Buffer(p);
}

struct SplitPhase {
  explicit SplitPhase(std::size_t n) : size(n), hi(allocateBuffer(n)), lo(allocateBuffer(n)) {}
  std::size_t size;
  Buffer hi;  // multiples of quantum
  Buffer lo;  // θ − hi, |lo| ≤ quantum/2 (+ rounding)
};

inline void twoSum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

// Phase in units of Σ(y − y_0) (τ0 cancels in every deviation), N_θ = M + 1 points, θ_0 = 0.
SplitPhase buildPhase(const std::vector<double>& rate) {
  const std::size_t n = rate.size() + 1;
  SplitPhase p(n);
  const double c = rate.empty() ? 0.0 : rate[0];
  double s_hi = 0.0, s_lo = 0.0, max_abs = 0.0;
  p.hi[0] = 0.0;
  p.lo[0] = 0.0;
  for (std::size_t i = 1; i < n; ++i) {
    double a_hi, a_lo;
    twoSum(rate[i - 1], -c, a_hi, a_lo);  // exact y − c
    double t, e;
    twoSum(s_hi, a_hi, t, e);
    e += s_lo + a_lo;
    s_hi = t + e;  // renormalize (fast two-sum, |t| ≥ |e|)
    s_lo = e - (s_hi - t);
    p.hi[i] = s_hi;
    p.lo[i] = s_lo;
    max_abs = std::max(max_abs, std::abs(s_hi));
  }
  if (max_abs == 0.0) return p;  // constant data: all zero, exactly
  int exponent = 0;
  std::frexp(max_abs, &exponent);  // max_abs < 2^exponent
  const double quantum = std::ldexp(1.0, exponent - 50);
  const double inv_quantum = std::ldexp(1.0, 50 - exponent);
  // Round to nearest by the 1.5·2^52 trick (|θ/q| < 2^50): std::nearbyint is a libm call that
  // touches the FP environment and cost ~0.4 s per 1e7 points.
  constexpr double kRound = 6755399441055744.0;  // 1.5 · 2^52
  for (std::size_t i = 1; i < n; ++i) {
    const double h = ((p.hi[i] * inv_quantum + kRound) - kRound) * quantum;
    p.lo[i] = (p.hi[i] - h) + p.lo[i];  // p.hi[i] − h is exact (both on the ulp grid of p.hi[i])
    p.hi[i] = h;
  }
  return p;
}

// Σ over j in [j0, j1) of (second or third difference at lag m)², 8 independent lanes.
// h[k], l[k]: the window of phase index j + k·m at the first term; terms j = 0 … len − 1.
template <int kOrder>
inline __attribute__((always_inline)) double blockSum(const double* const* h, const double* const* l,
                                                      std::int64_t len) {
  double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const double* h0 = h[0];
  const double* h1 = h[1];
  const double* h2 = h[2];
  const double* h3 = h[kOrder == 3 ? 3 : 2];
  const double* l0 = l[0];
  const double* l1 = l[1];
  const double* l2 = l[2];
  const double* l3 = l[kOrder == 3 ? 3 : 2];
  auto diff = [&](std::int64_t j) {
    if constexpr (kOrder == 2) {
      // (h2 + h0) − 2·h1 is exact (integers·quantum: |h2 + h0| < 2^51 q, result < 2^53 q) with or
      // without contraction to an FMA; the contracted form needs 1 add + 1 FMA instead of 3 adds,
      // which relieves the add ports that bound this loop (~12% on 110 τ × 1e7).
      const double dh = (h2[j] + h0[j]) - 2.0 * h1[j];
      const double dl = (l2[j] + l0[j]) - 2.0 * l1[j];
      return dh + dl;
    } else {
      const double dh = ((h3[j] - h0[j]) - 3.0 * (h2[j] - h1[j]));
      const double dl = ((l3[j] - l0[j]) - 3.0 * (l2[j] - l1[j]));
      return dh + dl;
    }
  };
  std::int64_t j = 0;
  for (; j + 8 <= len; j += 8) {
    for (int k = 0; k < 8; ++k) {
      const double d = diff(j + k);
      acc[k] += d * d;
    }
  }
  double tail = 0.0;
  for (; j < len; ++j) {
    const double d = diff(j);
    tail += d * d;
  }
  return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7])) + tail;
}

// For each cluster size, the terms of Σ_j (difference of order kOrder)² whose leading index
// j + kOrder·m lies in the block [p0, p1): all τ share the cached trailing windows. The phase
// lives in a ring of `ring` slots (index i at slot i mod ring) followed by a mirror of slots
// [0, kBlock), so every window of ≤ kBlock points is contiguous.
// Under ThreadSanitizer the clones' ifunc resolver runs while the dynamic loader relocates the
// executable, before the TSan runtime exists, and its instrumented code crashes every program that
// links this file; that build gets the portable code only. Clang (14) refuses target_clones on a
// function template, so clang builds (the fuzzers, clang-tidy) get the portable code as well.
#if defined(__SANITIZE_THREAD__) || defined(__clang__)
#define NF_SWEEP_CLONES
#else
#define NF_SWEEP_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#endif

template <int kOrder>
NF_SWEEP_CLONES void sweepBlock(const double* hi, const double* lo, std::int64_t ring, std::int64_t p0, std::int64_t p1,
                                const std::int64_t* ms, std::size_t count, double* sums, double* compensation) {
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t lead = kOrder * ms[i];
    const std::int64_t j0 = std::max<std::int64_t>(0, p0 - lead);
    const std::int64_t j1 = p1 - lead;
    if (j1 <= j0) continue;
    const double* h[4];
    const double* l[4];
    for (int k = 0; k <= kOrder; ++k) {
      const std::int64_t slot = (j0 + k * ms[i]) % ring;
      h[k] = hi + slot;
      l[k] = lo + slot;
    }
    const double b = blockSum<kOrder>(h, l, j1 - j0);
    // Neumaier across ~N/4096 blocks (inside a block the 8 lanes sum ≤ 512 positive terms each).
    const double t = sums[i] + b;
    compensation[i] += std::abs(sums[i]) >= std::abs(b) ? (sums[i] - t) + b : (b - t) + sums[i];
    sums[i] = t;
  }
}

// Identification averages z_k = (θ_{(k+1)f} − θ_{kf})/f, k < count, collected as the phase streams.
struct IdSeries {
  std::int64_t f = 1;
  std::int64_t count = 0;
  std::int64_t next = 0;  // next multiple k of f to read
  double prev_hi = 0.0, prev_lo = 0.0;
  std::vector<double> z;
};

// Overlapping Allan / Hadamard sums without a full phase array: the split phase is produced block
// by block into a ring of order·m_max + kBlock points (plus a kBlock mirror), ~35 MB instead of
// 160 MB for 1e7 samples at m ≤ M/9, so most first-touch page faults and half the memory go.
// The quantum comes from the bound Σ|y − c| ≥ max|θ| (one vectorized pass) instead of a serial
// double-double pass: q is at most a few powers of two coarser, the split stays exact.
void streamingOverlappingSums(const std::vector<double>& rate, int order, const std::vector<std::int64_t>& ms,
                              double* sums, double* compensation, std::vector<IdSeries>& ids) {
  const auto num_samples = static_cast<std::int64_t>(rate.size());
  const std::int64_t num_phase = num_samples + 1;
  const double c = rate.empty() ? 0.0 : rate[0];
  double bound = 0.0;
  for (double v : rate) bound += std::abs(v - c);
  // Σ of M non-negative doubles: relative error ≤ (M − 1)·2^-53; |v − c| rounding adds 2^-53.
  bound *= 1.0 + static_cast<double>(num_samples + 2) * 0x1p-52;
  if (bound == 0.0) {  // constant data: every phase point is exactly 0
    for (IdSeries& id : ids) id.z.assign(static_cast<std::size_t>(id.count), 0.0);
    return;
  }
  int exponent = 0;
  std::frexp(bound, &exponent);  // max|θ| ≤ bound < 2^exponent
  const double quantum = std::ldexp(1.0, exponent - 50);
  const double inv_quantum = std::ldexp(1.0, 50 - exponent);
  constexpr double kRound = 6755399441055744.0;  // 1.5 · 2^52, see buildPhase

  const std::int64_t m_max = ms.empty() ? 0 : *std::max_element(ms.begin(), ms.end());
  const std::int64_t need = std::min(order * m_max + kBlock, num_phase);
  const std::int64_t ring = (need + kBlock - 1) / kBlock * kBlock;
  const Buffer hi = allocateBuffer(static_cast<std::size_t>(ring + kBlock));
  const Buffer lo = allocateBuffer(static_cast<std::size_t>(ring + kBlock));
  for (IdSeries& id : ids) id.z.resize(static_cast<std::size_t>(id.count));

  double s_hi = 0.0, s_lo = 0.0;
  for (std::int64_t p0 = 0; p0 < num_phase; p0 += kBlock) {
    const std::int64_t p1 = std::min(num_phase, p0 + kBlock);
    const std::int64_t base = p0 % ring;  // a multiple of kBlock: the block does not wrap
    double* bh = hi.get() + base;
    double* bl = lo.get() + base;
    for (std::int64_t i = p0; i < p1; ++i) {
      if (i == 0) {
        bh[0] = 0.0;
        bl[0] = 0.0;
        continue;
      }
      double a_hi, a_lo;
      twoSum(rate[static_cast<std::size_t>(i - 1)], -c, a_hi, a_lo);  // exact y − c
      double t, e;
      twoSum(s_hi, a_hi, t, e);
      e += s_lo + a_lo;
      s_hi = t + e;
      s_lo = e - (s_hi - t);
      const double h = ((s_hi * inv_quantum + kRound) - kRound) * quantum;
      bh[i - p0] = h;
      bl[i - p0] = (s_hi - h) + s_lo;
    }
    if (base == 0) {
      std::copy(bh, bh + (p1 - p0), hi.get() + ring);
      std::copy(bl, bl + (p1 - p0), lo.get() + ring);
    }
    for (IdSeries& id : ids) {
      for (; id.next <= id.count && id.next * id.f < p1; ++id.next) {
        const std::int64_t slot = (id.next * id.f) % ring;
        const double h = hi[static_cast<std::size_t>(slot)], l = lo[static_cast<std::size_t>(slot)];
        if (id.next > 0) {
          id.z[static_cast<std::size_t>(id.next - 1)] =
              ((h - id.prev_hi) + (l - id.prev_lo)) / static_cast<double>(id.f);
        }
        id.prev_hi = h;
        id.prev_lo = l;
      }
    }
    if (order == 2) {
      sweepBlock<2>(hi.get(), lo.get(), ring, p0, p1, ms.data(), ms.size(), sums, compensation);
    } else {
      sweepBlock<3>(hi.get(), lo.get(), ring, p0, p1, ms.data(), ms.size(), sums, compensation);
    }
  }
}

double nonOverlappingSum(const SplitPhase& p, std::int64_t m, std::int64_t terms) {
  double sum = 0.0, comp = 0.0;
  for (std::int64_t k = 0; k < terms; ++k) {
    const std::int64_t j = k * m;
    const double dh = (p.hi[j + 2 * m] - p.hi[j + m]) - (p.hi[j + m] - p.hi[j]);
    const double dl = (p.lo[j + 2 * m] - p.lo[j + m]) - (p.lo[j + m] - p.lo[j]);
    const double d = dh + dl;
    const double sq = d * d;
    const double t = sum + sq;
    comp += sum >= sq ? (sum - t) + sq : (sq - t) + sum;
    sum = t;
  }
  return sum + comp;
}

NoiseType identifyFromPhase(const SplitPhase& p, std::int64_t num_samples, std::int64_t m) {
  const std::int64_t f = identificationFactor(num_samples, m);
  const std::int64_t count = std::min(num_samples / f, kMaxIdPoints);
  if (count < 4) return NoiseType::kWhiteRate;
  std::vector<double> z(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < count; ++k) {
    const std::int64_t a = k * f, b = a + f;
    z[static_cast<std::size_t>(k)] = ((p.hi[b] - p.hi[a]) + (p.lo[b] - p.lo[a])) / static_cast<double>(f);
  }
  return identifyFromAverages(std::move(z), 2);
}

}  // namespace

std::vector<Point> deviation(const std::vector<double>& rate, double sample_rate_hz,
                             const std::vector<std::int64_t>& cluster_sizes, const Options& options) {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    throw std::invalid_argument("allan: sample rate must be positive and finite");
  }
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    throw std::invalid_argument("allan: confidence must be in (0, 1)");
  }
  const auto num_samples = static_cast<std::int64_t>(rate.size());
  const int order = options.estimator == Estimator::kOverlappingHadamard ? 3 : 2;
  for (std::int64_t m : cluster_sizes) {
    // Overlapping Allan: ≥ 1 term needs M ≥ 2m; non-overlapping: 2 clusters; Hadamard: 3 clusters.
    if (m < 1) throw std::invalid_argument("allan: cluster size m=" + std::to_string(m) + " must be >= 1");
    if (num_samples < order * m) throw std::invalid_argument(fitMessage(m, order * m, num_samples));
  }
  checkFinite(rate);
  const std::int64_t num_phase = num_samples + 1;
  const std::size_t count = cluster_sizes.size();

  std::vector<double> sums(count, 0.0), comp(count, 0.0);
  std::vector<std::int64_t> terms(count, 0);
  std::vector<NoiseType> noise(count, NoiseType::kWhiteRate);
  if (options.estimator == Estimator::kAllan) {
    const SplitPhase phase = buildPhase(rate);
    for (std::size_t i = 0; i < count; ++i) {
      terms[i] = num_samples / cluster_sizes[i] - 1;
      sums[i] = nonOverlappingSum(phase, cluster_sizes[i], terms[i]);
      if (!options.noise) noise[i] = identifyFromPhase(phase, num_samples, cluster_sizes[i]);
    }
  } else {
    std::vector<IdSeries> ids;  // one per distinct identification factor
    std::vector<std::size_t> id_of(count, 0);
    if (!options.noise) {
      for (std::size_t i = 0; i < count; ++i) {
        const std::int64_t f = identificationFactor(num_samples, cluster_sizes[i]);
        auto it = std::find_if(ids.begin(), ids.end(), [f](const IdSeries& s) { return s.f == f; });
        if (it == ids.end()) {
          IdSeries s;
          s.f = f;
          s.count = std::min(num_samples / f, kMaxIdPoints);
          ids.push_back(std::move(s));
          it = ids.end() - 1;
        }
        id_of[i] = static_cast<std::size_t>(it - ids.begin());
      }
    }
    streamingOverlappingSums(rate, order, cluster_sizes, sums.data(), comp.data(), ids);
    for (std::size_t i = 0; i < count; ++i) {
      sums[i] += comp[i];
      terms[i] = num_phase - order * cluster_sizes[i];
      if (!options.noise) {
        const IdSeries& s = ids[id_of[i]];
        noise[i] = s.count < 4 ? NoiseType::kWhiteRate : identifyFromAverages(s.z, 2);
      }
    }
  }

  const double beta = 1.0 - options.confidence;
  std::vector<Point> out(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::int64_t m = cluster_sizes[i];
    const double md = static_cast<double>(m);
    const double scale = order == 2 ? 2.0 : 6.0;  // AVAR ½ E[Δ²]; HVAR ⅙ E[Δ³²]
    const double variance = sums[i] / (scale * md * md * static_cast<double>(terms[i]));
    Point& pt = out[i];
    pt.m = m;
    pt.tau = md / sample_rate_hz;
    pt.deviation = std::sqrt(variance);
    pt.terms = terms[i];
    pt.noise = options.noise ? *options.noise : noise[i];
    const int alpha = static_cast<int>(pt.noise);
    switch (options.estimator) {
      case Estimator::kOverlappingAllan:
        pt.edf = overlappingAllanEdf(pt.noise, num_phase, m);
        break;
      case Estimator::kAllan:
        pt.edf = greenhallEdf(alpha, 2, m, num_phase, false);
        break;
      case Estimator::kOverlappingHadamard:
        pt.edf = greenhallEdf(alpha, 3, m, num_phase, true);
        break;
    }
    // The simple formulas can dip below 1 at the edge of validity (few clusters); χ² needs edf > 0.
    pt.edf = std::max(pt.edf, 1.0);
    pt.lo = pt.deviation * std::sqrt(pt.edf / chiSquareQuantile(1.0 - beta / 2.0, pt.edf));
    pt.hi = pt.deviation * std::sqrt(pt.edf / chiSquareQuantile(beta / 2.0, pt.edf));
  }
  return out;
}

}  // namespace nf::est::allan
