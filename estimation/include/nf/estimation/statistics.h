#pragma once
// Small distribution functions needed for confidence intervals (χ² bands of RMS values, Allan
// deviation intervals) and the selective (post-selection) intervals of the Allan fit. Accurate to
// ~1e-12 relative; no external dependency.
#include <vector>

namespace nf::est {

/// Regularized lower incomplete gamma P(a, x), a > 0, x ≥ 0.
double regularizedGammaP(double a, double x);
/// CDF of χ² with k degrees of freedom (k > 0, need not be an integer).
double chiSquareCdf(double x, double k);
/// Quantile: x with chiSquareCdf(x, k) = p, 0 < p < 1.
double chiSquareQuantile(double p, double k);

/// 95 % (or other) interval of an RMS computed from n zero-mean normal errors:
/// RMS·[sqrt(n/χ²_{1−β/2,n}), sqrt(n/χ²_{β/2,n})] (docs/theory.md §10).
struct Interval {
  double lo;
  double hi;
};
Interval rmsConfidenceFactors(int n, double confidence = 0.95);

/// ln Φ(x) of the standard normal, also far in the lower tail.
double logNormalCdf(double x);

/// Selective inference for a one-dimensional selection (Lee, Sun, Sun & Taylor 2016): z ~ N(μ, 1)
/// observed only because z < a (a term left out when its χ² drop z² is below its price a²). The
/// upper bound U at confidence c: Φ(z − U)/Φ(a − U) = 1 − c, clipped at 0. For z ≥ a (not
/// selected by z) the plain one-sided bound z + Φ⁻¹(c), clipped at 0.
double selectiveUpperBound(double z, double a, double confidence);

/// One candidate model's evidence about a coefficient: weight (exp(−Δscore/2)), its estimate c,
/// its σ s > 0, and the threshold a on c/s above which that model keeps the coefficient's term
/// (−∞: the term is not there by its z, e.g. required).
struct SelectedEstimate {
  double weight = 1.0;
  double c = 0.0;
  double s = 1.0;
  double a = -1e300;
};

/// The model-averaged tail-area interval (Turek & Fletcher 2012, "MATA") of a coefficient, each
/// candidate's tail conditional on its selection event c/s > a: the limits θ at which
/// Σ w_k F_k(θ) / Σ w_k = 1 − α/2 (lower, clipped at 0) and α/2 (upper), with
/// F_k(θ) = P(Z ≤ c_k/s_k | Z > a_k) for Z ~ N(θ/s_k, 1) (a plain normal tail when c_k/s_k < a_k).
/// One candidate with a = −∞ gives c ± Φ⁻¹(1 − α/2) s.
Interval selectiveAveragedInterval(const std::vector<SelectedEstimate>& candidates, double confidence);

/// Selective inference for a selection of any shape along one direction (the polyhedral lemma of
/// Lee, Sun, Sun & Taylor 2016, with the selection region found numerically): x ~ N(μ, s²) observed
/// only because it fell in `support`, ascending disjoint intervals (ends may be ±∞) one of which
/// holds x. Returns the μ at which P(X ≤ x | X ∈ support) = p; that probability falls in μ, so
/// p = 1 − c gives a one-sided upper limit at confidence c and p = 1 − α/2, α/2 the two ends of a
/// two-sided interval. A single interval (−∞, a) is selectiveUpperBound's case.
double truncatedNormalMeanAt(double x, double s, const std::vector<Interval>& support, double p);

}  // namespace nf::est
