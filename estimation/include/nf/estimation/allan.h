#pragma once
// Allan-family deviations of rate data (IEEE Std 952 / 1554; docs/theory.md §12): overlapping
// Allan (the estimator of allantools' `oadev`, data_type='freq'), non-overlapping Allan, and
// overlapping Hadamard; cluster-size sets; equivalent-degrees-of-freedom confidence intervals.
// Units: whatever the input rate is in (rad/s inside nfbench); τ in seconds. No I/O.
#include <cstdint>
#include <optional>
#include <vector>

namespace nf::est::allan {

enum class Estimator {
  kOverlappingAllan,     ///< OADEV, the default
  kAllan,                ///< non-overlapping ADEV
  kOverlappingHadamard,  ///< OHDEV: third differences of phase, insensitive to a rate ramp
};

/// Dominant noise at a τ, by the exponent α of the *rate* PSD S_y(f) ∝ f^α (§12.2).
enum class NoiseType {
  kWhitePhase = 2,  ///< quantization
  kFlickerPhase = 1,
  kWhiteRate = 0,       ///< angle random walk
  kFlickerRate = -1,    ///< bias instability
  kRandomWalkRate = -2  ///< rate random walk
};

/// Cluster sizes m (τ = m/rate), ascending, unique, each with at least `min_clusters` clusters
/// (m ≤ M/min_clusters for M samples; the IEEE minimum spacing is the octave).
std::vector<std::int64_t> octaveClusterSizes(std::int64_t num_samples, int min_clusters = 9);
std::vector<std::int64_t> perDecadeClusterSizes(std::int64_t num_samples, int per_decade, int min_clusters = 9);
std::vector<std::int64_t> allClusterSizes(std::int64_t num_samples, int min_clusters = 9);
/// τ list [s] → nearest cluster sizes (throws std::invalid_argument naming a τ that is below 1/rate
/// or leaves fewer than min_clusters clusters).
std::vector<std::int64_t> clusterSizesForTaus(const std::vector<double>& taus_s, double sample_rate_hz,
                                              std::int64_t num_samples, int min_clusters = 9);

struct Options {
  Estimator estimator = Estimator::kOverlappingAllan;
  double confidence = 0.683;       ///< two-sided confidence of [lo, hi]
  std::optional<NoiseType> noise;  ///< given noise type for the EDF; identified per τ if empty
};

struct Point {
  double tau = 0.0;                         ///< [s]
  std::int64_t m = 0;                       ///< cluster size
  double deviation = 0.0;                   ///< σ(τ), input units
  double lo = 0.0;                          ///< lower confidence bound of σ(τ)
  double hi = 0.0;                          ///< upper confidence bound of σ(τ)
  std::int64_t terms = 0;                   ///< number of squared differences averaged
  double edf = 0.0;                         ///< equivalent degrees of freedom used for [lo, hi]
  NoiseType noise = NoiseType::kWhiteRate;  ///< noise type used for the EDF
};

/// Deviation of rate samples y (uniform at sample_rate_hz) at each cluster size. Throws
/// std::invalid_argument if a cluster size does not fit (fewer than 2 clusters, m < 1) or the data
/// holds a non-finite value (naming its sample index).
std::vector<Point> deviation(const std::vector<double>& rate, double sample_rate_hz,
                             const std::vector<std::int64_t>& cluster_sizes, const Options& options = {});

/// Noise type at cluster size m from the lag-1 autocorrelation of the m-averaged data
/// (Riley & Greenhall's method; NIST SP 1065 §5.6).
NoiseType identifyNoise(const std::vector<double>& rate, std::int64_t m);

/// Equivalent degrees of freedom of the overlapping AVAR (§12.2), N = number of phase points.
double overlappingAllanEdf(NoiseType noise, std::int64_t num_phase_points, std::int64_t m);

}  // namespace nf::est::allan
