#pragma once
// Small distribution functions needed for confidence intervals (χ² bands of RMS values, Allan
// deviation intervals). Accurate to ~1e-12 relative; no external dependency.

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

}  // namespace nf::est
