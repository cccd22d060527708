// Coverage of the Allan noise-term fit (fitNoiseModel, docs/allan.md "Coverage"): records of known
// noise from a generator independent of the fit (tests/estimation/independent_noise.h, checked
// against the closed forms by test_independent_noise), OADEV at 10 points per decade, the fit at
// 68.3 % and at 95 %. Per class and term: median estimate/truth, spread/half-width (the estimates'
// (q84 − q16)/2 over the median reported 68.3 % half-width; 1 for honest intervals), coverage at
// both confidences (an unresolved term counts as covered when its upper bound holds the truth),
// how often a term is resolved (for a term whose truth is 0: the false-resolution rate), and the
// reduced χ² distribution and misfit rate.
//
// A fourth table shows the selection effect: the median estimate/truth of each term with a truth in
// the fit of the true term set (GLS under its own covariance, no selection) over all records, and
// over the records where the default fit resolved the term.
//
//   bench_allan_coverage [--records N] [--samples M] [--class NAME]... [--seed S] [--penalty X]
//                        [--verbose] [--dump FILE] [--curves DIR] [--bias]
//                        [--covariance [--warmup F]]
// --dump writes one CSV line per record and term (value, lo, hi and resolved at both confidences,
// and the true-term-set fit's value and 68.3 % interval) for analyses beyond the tables. --bias
// runs only the analysis of an off-centre true-term-set fit (biasAnalysis) for the classes given.
// --curves keeps each class's generated OADEV curves in DIR (one file per class, seed and record
// length) and reads them back on the next run, so that a change to the fit is measured on the
// same records in a fraction of the time (generating 1e6 samples costs more than fitting them).
// Defaults: 100 records of 1e6 samples at 100 Hz per class (the short class: M/10). A CI-sized run:
// --records 10 --samples 100000.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../tests/estimation/independent_noise.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/allan_covariance.h"
#include "nf/estimation/allan_fit.h"
#include "nf/estimation/statistics.h"

#include <Eigen/Dense>

namespace {

using namespace nf::est::allan;
using nf::testing::datasheetSpec;
using nf::testing::NoiseSpec;

struct NoiseClass {
  std::string name;
  NoiseSpec spec;  ///< rate unit deg/h: N [deg/h·√s], B [deg/h], K [deg/h/√s], σ_GM [deg/h], Q [deg/h·s]
  bool markov_required = false;
  double samples_factor = 1.0;
  double ramp = 0.0;  ///< rate ramp R [deg/h/s], added to the generated rate (a deterministic term)
};

NoiseSpec withQuantization(NoiseSpec spec, double q_deg_h_s) {
  spec.quantization = q_deg_h_s;
  return spec;
}

std::vector<NoiseClass> classes() {
  const NoiseSpec fog = datasheetSpec(0.02, 0.1, 0.5), mems = datasheetSpec(0.3, 5.0, 20.0);
  return {
      {"tactical FOG", fog},
      {"MEMS short flat", mems},
      {"GM-dominated", datasheetSpec(0.1, 0.0, 0.0, 2.0, 30.0)},
      {"GM-dominated --markov", datasheetSpec(0.1, 0.0, 0.0, 2.0, 30.0), true},
      {"no RRW", datasheetSpec(0.3, 5.0, 0.0)},
      {"short MEMS", mems, false, 0.1},
      // A ramp whose AVAR R²τ²/2 is 4× the RRW's at 300 s: resolved in most records, so that the
      // cross term of ramp and noise (docs/allan.md) would show in R's coverage.
      {"MEMS + ramp", mems, false, 1.0, 0.0314},
      // Every long-τ term at once: the FOG's floor and rise with a Gauss–Markov bump between them
      // (its peak, 0.62 σ_GM at 1.89 τ_m = 38 s, about the curve's level there), so that B, K and
      // a Markov candidate compete in the selection the conditional intervals model.
      {"FOG + Markov", datasheetSpec(0.02, 0.1, 0.5, 0.3, 20.0)},
      // Four more, added after the fit's rules were set (their first run is the table's): a MEMS
      // bump at the curve's level (peak 6.2 deg/h at 9.5 s, where N alone gives 5.8), a
      // navigation-grade FOG, the FOG at a tenth of the record, a bump above a floor and no rise.
      {"MEMS + Markov", datasheetSpec(0.3, 5.0, 20.0, 10.0, 5.0)},
      {"navigation FOG", datasheetSpec(0.002, 0.005, 0.05)},
      {"short FOG", fog, false, 0.1},
      {"Markov over a floor", datasheetSpec(0.3, 5.0, 0.0, 10.0, 20.0)},
      // Added later still, with a generator that can quantize: the MEMS class with Q = 2 arcsec
      // (2 deg/h·s), which holds the curve below 0.04 s (at 0.01 s, 3Q²/τ² is 3.7 times N²/τ).
      {"MEMS + quantization", withQuantization(mems, 2.0)},
  };
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double x = p * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(x);
  const double f = x - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

/// --curves: the OADEV curves of one class, seed and record length, read from DIR when an earlier
/// run wrote them, generated (and appended) otherwise. The file is raw Point structs, this build's
/// layout: a cache for reruns on one machine, not an exchange format.
class CurveCache {
 public:
  CurveCache(const std::string& dir, const std::string& class_name, std::uint64_t seed, std::int64_t n, bool octave) {
    if (dir.empty()) return;
    std::string stem;
    for (char ch : class_name) stem += std::isalnum(static_cast<unsigned char>(ch)) != 0 ? ch : '_';
    path_ =
        dir + "/" + stem + "_" + std::to_string(seed) + "_" + std::to_string(n) + (octave ? "_octave" : "") + ".curves";
    if (std::FILE* in = std::fopen(path_.c_str(), "rb")) {
      std::uint64_t count = 0;
      while (std::fread(&count, sizeof count, 1, in) == 1 && count > 0 && count < 10000) {
        std::vector<Point> c(count);
        if (std::fread(c.data(), sizeof(Point), count, in) != count) break;
        curves_.push_back(std::move(c));
      }
      std::fclose(in);
    }
  }
  template <class Generate>
  std::vector<Point> curve(int record, Generate generate) {
    const auto r = static_cast<std::size_t>(record);
    if (r < curves_.size()) return curves_[r];
    std::vector<Point> c = generate();
    if (!path_.empty() && r == curves_.size()) {
      curves_.push_back(c);
      if (std::FILE* out = std::fopen(path_.c_str(), "ab")) {
        const std::uint64_t count = c.size();
        std::fwrite(&count, sizeof count, 1, out);
        std::fwrite(c.data(), sizeof(Point), c.size(), out);
        std::fclose(out);
      }
    }
    return c;
  }

 private:
  std::string path_;
  std::vector<std::vector<Point>> curves_;
};

struct TermStats {
  std::vector<double> ratio, half_width;  ///< resolved records only
  int resolved = 0, covered68 = 0, covered95 = 0;
  /// Records where the fit stated nothing about a term with a truth (τ_m where σ_GM is not
  /// resolved): no claim, so no coverage, and the coverage is over the rest.
  int unstated = 0;
  /// At 95 %: records resolved, and how many of them (and of the rest, by the upper bound) held the
  /// truth; a shortfall of the resolved ones is a selection effect, of the rest a bound too low.
  int resolved95 = 0, resolved95_covered = 0, bound95_covered = 0;
};

void tally(TermStats& s, const Term& t68, const Term& t95, double truth) {
  if (!t68.fitted) {
    // A term the fit says nothing about (the τ_m of an unresolved Markov term): whose truth is 0,
    // covered; otherwise left out of its coverage, which is that of the statements made.
    s.covered68 += truth == 0.0;
    s.covered95 += truth == 0.0;
    s.unstated += truth != 0.0;
    return;
  }
  if (t68.resolved) {
    ++s.resolved;
    if (truth > 0.0) s.ratio.push_back(t68.value / truth);
    s.half_width.push_back(0.5 * (t68.hi - t68.lo));
    s.covered68 += t68.lo <= truth && truth <= t68.hi;
  } else {
    s.covered68 += truth <= t68.hi;
  }
  if (t95.resolved) {
    const bool in = t95.lo <= truth && truth <= t95.hi;
    s.covered95 += in;
    ++s.resolved95;
    s.resolved95_covered += in;
  } else {
    s.covered95 += truth <= t95.hi;
    s.bound95_covered += truth <= t95.hi;
  }
}

/// The cluster sizes of the fit's long-τ limit for n samples (10 per decade, ≥ 16 clusters).
std::vector<std::int64_t> fittedClusterSizes(std::int64_t n) {
  std::vector<std::int64_t> ms;
  for (std::int64_t m : perDecadeClusterSizes(n, 10))
    if (static_cast<double>(n) / static_cast<double>(m) >= 16.0) ms.push_back(m);
  return ms;
}

/// The AVAR coefficients of a class's quantization, white rate, flicker and RRW (all but its Markov term).
AvarModel nonMarkovModel(const NoiseSpec& spec) {
  AvarModel truth;
  truth.c_n = spec.arw * spec.arw;
  truth.c_b = 2.0 * std::log(2.0) / 3.14159265358979323846 * spec.flicker_b * spec.flicker_b;
  truth.c_k = spec.rrw * spec.rrw / 3.0;
  truth.c_q = 3.0 * spec.quantization * spec.quantization;
  return truth;
}

/// --bias: where an off-centre estimate of the true term set comes from (docs/allan.md, "short
/// MEMS N"). Per component of the class (each generated alone, same seeds), the mean σ̂² over the
/// records against the closed form at each fitted τ, and what that deviation does to the GLS fit
/// of the true terms under the *true* Σ (a linear estimator: its bias is the GLS of the mean
/// deviation). Then, over records of the whole class, the z-scores of that fit without the
/// constraint c ≥ 0 and with a negative K clamped at 0 (the others refitted, as NNLS does).
void biasAnalysis(const NoiseClass& nc, std::int64_t n, int records, std::uint64_t seed) {
  if (nc.spec.quantization > 0.0) {
    std::printf("bias analysis, %s: not built for a class with quantization (its design has N, B and K)\n",
                nc.name.c_str());
    return;
  }
  const std::vector<std::int64_t> ms = fittedClusterSizes(n);
  const auto np = static_cast<Eigen::Index>(ms.size());
  const NoiseSpec& full = nc.spec;
  const AvarModel truth = nonMarkovModel(full);
  std::vector<int> cols;  // 0 N, 1 B, 2 K
  if (truth.c_n > 0.0) cols.push_back(0);
  if (truth.c_b > 0.0) cols.push_back(1);
  if (truth.c_k > 0.0) cols.push_back(2);
  const double truth_c[3] = {truth.c_n, truth.c_b, truth.c_k};
  const char* col_names[3] = {"N", "B", "K"};
  const auto nc_cols = static_cast<Eigen::Index>(cols.size());
  Eigen::MatrixXd design(np, nc_cols);
  std::vector<double> tau(ms.size());
  for (Eigen::Index i = 0; i < np; ++i) {
    tau[static_cast<std::size_t>(i)] = static_cast<double>(ms[static_cast<std::size_t>(i)]) / full.rate_hz;
    for (Eigen::Index k = 0; k < nc_cols; ++k) {
      const double t = tau[static_cast<std::size_t>(i)];
      design(i, k) = cols[static_cast<std::size_t>(k)] == 0   ? 1.0 / t
                     : cols[static_cast<std::size_t>(k)] == 1 ? 1.0
                                                              : t;
    }
  }
  Eigen::MatrixXd cov;
  {
    const std::vector<Point> c0 = deviation(nf::testing::generateNoise(full, n, seed), full.rate_hz, ms);
    cov = avarCovariance(c0, n, truth);
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(cov);
  const Eigen::MatrixXd a = llt.matrixL().solve(design);
  const Eigen::MatrixXd f = (a.transpose() * a).inverse();
  auto gls = [&](const Eigen::VectorXd& y) { return Eigen::VectorXd(f * a.transpose() * llt.matrixL().solve(y)); };
  std::printf("bias analysis, %s, %lld samples, %d records, %lld fitted points\n", nc.name.c_str(),
              static_cast<long long>(n), records, static_cast<long long>(np));
  for (int comp = 0; comp < 3; ++comp) {
    NoiseSpec one;
    one.rate_hz = full.rate_hz;
    if (comp == 0) one.arw = full.arw;
    if (comp == 1) one.flicker_b = full.flicker_b;
    if (comp == 2) one.rrw = full.rrw;
    if (!(one.arw > 0.0 || one.flicker_b > 0.0 || one.rrw > 0.0)) continue;
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(np);
    for (int r = 0; r < records; ++r) {
      const std::vector<Point> c =
          deviation(nf::testing::generateNoise(one, n, seed + 7919u * static_cast<std::uint64_t>(r)), full.rate_hz, ms);
      for (Eigen::Index i = 0; i < np; ++i)
        mean(i) += c[static_cast<std::size_t>(i)].deviation * c[static_cast<std::size_t>(i)].deviation / records;
    }
    Eigen::VectorXd dev(np);
    std::printf("  %s alone: mean/closed form at tau =", col_names[comp]);
    for (Eigen::Index i = 0; i < np; ++i) {
      const double closed = nf::testing::closedFormAvar(one, tau[static_cast<std::size_t>(i)]);
      dev(i) = mean(i) - closed;
      if (i % 5 == 0 || i + 1 == np) std::printf(" %.3g s: %.4f", tau[static_cast<std::size_t>(i)], mean(i) / closed);
    }
    const Eigen::VectorXd b = gls(dev);
    std::printf("\n    bias it gives the true-Σ GLS, in σ:");
    for (Eigen::Index k = 0; k < nc_cols; ++k)
      std::printf(" %s %+.3f", col_names[cols[static_cast<std::size_t>(k)]], b(k) / std::sqrt(f(k, k)));
    std::printf("\n");
  }
  std::vector<double> z_free(static_cast<std::size_t>(nc_cols), 0.0), z2_free(z_free), z_clamped(z_free);
  int clamped = 0;
  const auto k_col = static_cast<Eigen::Index>(std::find(cols.begin(), cols.end(), 2) - cols.begin());
  for (int r = 0; r < records; ++r) {
    const std::vector<Point> c =
        deviation(nf::testing::generateNoise(full, n, seed + 7919u * static_cast<std::uint64_t>(r)), full.rate_hz, ms);
    Eigen::VectorXd y(np);
    for (Eigen::Index i = 0; i < np; ++i)
      y(i) = c[static_cast<std::size_t>(i)].deviation * c[static_cast<std::size_t>(i)].deviation;
    Eigen::VectorXd x = gls(y);
    for (Eigen::Index k = 0; k < nc_cols; ++k) {
      const double z = (x(k) - truth_c[cols[static_cast<std::size_t>(k)]]) / std::sqrt(f(k, k));
      z_free[static_cast<std::size_t>(k)] += z / records;
      z2_free[static_cast<std::size_t>(k)] += z * z / records;
    }
    if (k_col < nc_cols && x(k_col) < 0.0) {
      ++clamped;
      std::vector<Eigen::Index> keep;
      for (Eigen::Index k = 0; k < nc_cols; ++k)
        if (k != k_col) keep.push_back(k);
      Eigen::MatrixXd a2(np, static_cast<Eigen::Index>(keep.size()));
      for (std::size_t k = 0; k < keep.size(); ++k) a2.col(static_cast<Eigen::Index>(k)) = a.col(keep[k]);
      const Eigen::VectorXd x2 = (a2.transpose() * a2).ldlt().solve(a2.transpose() * llt.matrixL().solve(y));
      x.setZero();
      for (std::size_t k = 0; k < keep.size(); ++k) x(keep[k]) = x2(static_cast<Eigen::Index>(k));
    }
    for (Eigen::Index k = 0; k < nc_cols; ++k)
      z_clamped[static_cast<std::size_t>(k)] +=
          (x(k) - truth_c[cols[static_cast<std::size_t>(k)]]) / std::sqrt(f(k, k)) / records;
  }
  std::printf("  whole class, true-Sigma GLS of the true terms (z mean, rms; se of a mean %.3f):",
              1.0 / std::sqrt(records));
  for (Eigen::Index k = 0; k < nc_cols; ++k)
    std::printf(" %s %+.3f %.3f", col_names[cols[static_cast<std::size_t>(k)]], z_free[static_cast<std::size_t>(k)],
                std::sqrt(z2_free[static_cast<std::size_t>(k)]));
  std::printf("\n  with a negative K clamped at 0 (%d of %d records): z mean", clamped, records);
  for (Eigen::Index k = 0; k < nc_cols; ++k)
    std::printf(" %s %+.3f", col_names[cols[static_cast<std::size_t>(k)]], z_clamped[static_cast<std::size_t>(k)]);
  std::printf("\n");
}

/// --covariance: the analytic covariance of the σ̂² at the true terms against the scatter of the
/// generator's records, per τ pair (docs/allan.md, "B's σ"). Per fitted point: the sample variance
/// over the analytic one, and the sample and analytic correlation with the points 1, 5 and 10
/// further; then the variance of each coefficient of the true-term-set GLS under the analytic Σ
/// over what that Σ predicts (the z rms²), and the same variance predicted by the sample
/// covariance (wᵀ S w / wᵀ Σ w, the same ratio without the coefficients' own scatter). `warmup`
/// generates (1 + warmup)·n samples and keeps the last n (a flicker record that does not start at
/// rest).
void covarianceAnalysis(const NoiseClass& nc, std::int64_t n, int records, std::uint64_t seed, double warmup) {
  const std::vector<std::int64_t> ms = fittedClusterSizes(n);
  const auto np = static_cast<Eigen::Index>(ms.size());
  const NoiseSpec& spec = nc.spec;
  AvarModel truth = nonMarkovModel(spec);
  truth.c_gm = spec.gm_sigma * spec.gm_sigma;
  truth.tau_m = spec.gm_tau_s;
  const auto extra = static_cast<std::int64_t>(warmup * static_cast<double>(n));
  Eigen::MatrixXd x(records, np);
  std::vector<Point> c;
  for (int r = 0; r < records; ++r) {
    std::vector<double> y = nf::testing::generateNoise(spec, n + extra, seed + 7919u * static_cast<std::uint64_t>(r));
    y.erase(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(extra));
    c = deviation(y, spec.rate_hz, ms);
    for (Eigen::Index i = 0; i < np; ++i)
      x(r, i) = c[static_cast<std::size_t>(i)].deviation * c[static_cast<std::size_t>(i)].deviation;
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  const Eigen::MatrixXd centred = x.rowwise() - mean;
  const Eigen::MatrixXd sample = centred.transpose() * centred / (records - 1);
  const Eigen::MatrixXd cov = avarCovariance(c, n, truth);
  std::printf("covariance analysis, %s, %lld samples (warm-up %lld), %d records, %lld points\n", nc.name.c_str(),
              static_cast<long long>(n), static_cast<long long>(extra), records, static_cast<long long>(np));
  std::printf(
      "| tau [s] | mean/model | var ratio | rho+1 sample/model | rho+5 | rho+10 |\n|---|---|---|---|---|---|\n");
  for (Eigen::Index i = 0; i < np; ++i) {
    const double tau = static_cast<double>(ms[static_cast<std::size_t>(i)]) / spec.rate_hz;
    std::string rho;
    for (Eigen::Index d : {1, 5, 10}) {
      if (i + d >= np) {
        rho += " | —";
        continue;
      }
      const double rs = sample(i, i + d) / std::sqrt(sample(i, i) * sample(i + d, i + d));
      const double ra = cov(i, i + d) / std::sqrt(cov(i, i) * cov(i + d, i + d));
      char b[64];
      std::snprintf(b, sizeof b, " | %.3f/%.3f", rs, ra);
      rho += b;
    }
    const double model_avar = nf::testing::closedFormAvar(spec, tau);
    std::printf("| %.4g | %.4f | %.3f%s |\n", tau, mean(i) / model_avar, sample(i, i) / cov(i, i), rho.c_str());
  }
  // The true-term-set GLS (N, B, K; the Markov classes: N only with σ_GM's shape at the true τ_m).
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> cols;
  std::vector<double> true_c;
  Eigen::VectorXd tau(np);
  for (Eigen::Index i = 0; i < np; ++i) tau(i) = static_cast<double>(ms[static_cast<std::size_t>(i)]) / spec.rate_hz;
  if (truth.c_q > 0.0) {
    names.emplace_back("Q");
    true_c.push_back(truth.c_q);
    cols.emplace_back(tau.cwiseInverse().cwiseAbs2());
  }
  if (truth.c_n > 0.0) {
    names.emplace_back("N");
    true_c.push_back(truth.c_n);
    cols.emplace_back(tau.cwiseInverse());
  }
  if (truth.c_b > 0.0) {
    names.emplace_back("B");
    true_c.push_back(truth.c_b);
    cols.emplace_back(Eigen::VectorXd::Ones(np));
  }
  if (truth.c_k > 0.0) {
    names.emplace_back("K");
    true_c.push_back(truth.c_k);
    cols.emplace_back(tau);
  }
  if (truth.c_gm > 0.0) {
    NoiseSpec unit;
    unit.rate_hz = spec.rate_hz;
    unit.gm_sigma = 1.0;
    unit.gm_tau_s = spec.gm_tau_s;
    Eigen::VectorXd g(np);
    for (Eigen::Index i = 0; i < np; ++i) g(i) = nf::testing::closedFormAvar(unit, tau(i));
    names.emplace_back("sigma_GM^2");
    true_c.push_back(truth.c_gm);
    cols.emplace_back(g);
  }
  Eigen::MatrixXd design(np, static_cast<Eigen::Index>(cols.size()));
  for (std::size_t k = 0; k < cols.size(); ++k) design.col(static_cast<Eigen::Index>(k)) = cols[k];
  const Eigen::MatrixXd ci = cov.inverse();
  const Eigen::MatrixXd f = (design.transpose() * ci * design).inverse();
  const Eigen::MatrixXd w = f * design.transpose() * ci;  // rows: the GLS weights of each coefficient
  const Eigen::MatrixXd est = w * x.transpose();          // coefficients × records
  std::printf(
      "true-term-set GLS under the model's Sigma: var over predicted (sample of the estimates; by the "
      "sample covariance)\n");
  for (std::size_t k = 0; k < names.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    const Eigen::VectorXd e = est.row(kk).transpose();
    const double m = e.mean();
    const double v = (e.array() - m).square().sum() / (records - 1);
    const double by_sample = (w.row(kk) * sample * w.row(kk).transpose())(0, 0);
    std::printf("  %s: z mean %+.3f, var ratio %.3f (se %.3f), wSw/wCw %.3f\n", names[k].c_str(),
                (m - true_c[k]) / std::sqrt(f(kk, kk)), v / f(kk, kk), std::sqrt(2.0 / (records - 1)),
                by_sample / f(kk, kk));
  }
}

}  // namespace

int main(int argc, char** argv) {
  int records = 100;
  std::int64_t samples = 1000000;
  std::uint64_t seed = 20261224;
  std::vector<std::string> only;
  double penalty = 0.0;     // ModelFitOptions::term_penalty (0: its default)
  bool verbose = false;     // the fit's warnings per record on stderr
  bool bias = false;        // --bias: the true-term-set analysis only
  bool covariance = false;  // --covariance: the analytic Σ against the records' scatter
  bool octave = false;      // --octave: curves on 2^k samples instead of 10 per decade
  double warmup = 0.0;      // --warmup F: (1 + F)·n samples generated, the first F·n dropped
  std::string dump_path;
  std::string curves_dir;  // --curves DIR: generated curves kept there and read back on a rerun
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--records" && has_value) {
      records = std::atoi(argv[++i]);
    } else if (a == "--samples" && has_value) {
      samples = std::atoll(argv[++i]);
    } else if (a == "--seed" && has_value) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--bias") {
      bias = true;
    } else if (a == "--covariance") {
      covariance = true;
    } else if (a == "--warmup" && has_value) {
      warmup = std::atof(argv[++i]);
    } else if (a == "--octave") {
      octave = true;
    } else if (a == "--verbose") {
      verbose = true;
    } else if (a == "--dump" && has_value) {
      dump_path = argv[++i];
    } else if (a == "--curves" && has_value) {
      curves_dir = argv[++i];
    } else if (a == "--penalty" && has_value) {
      penalty = std::atof(argv[++i]);
    } else if (a == "--class" && has_value) {
      only.emplace_back(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: %s [--records N] [--samples M] [--class NAME]... [--seed S] [--penalty X] [--octave] "
                   "[--verbose] [--dump FILE] [--curves DIR] [--bias] [--covariance [--warmup F]]\n",
                   argv[0]);
      return 2;
    }
  }
  if (records < 2 || samples < 10000) {
    std::fprintf(stderr, "bench_allan_coverage: --records must be >= 2 and --samples >= 10000\n");
    return 2;
  }
  if (octave && (covariance || bias)) {
    std::fprintf(stderr,
                 "bench_allan_coverage: --octave is for the coverage run; --bias and --covariance use the "
                 "fitted range at 10 per decade\n");
    return 2;
  }
  if (covariance) {
    for (const NoiseClass& nc : classes()) {
      if (!only.empty() && std::find(only.begin(), only.end(), nc.name) == only.end()) continue;
      covarianceAnalysis(nc, static_cast<std::int64_t>(static_cast<double>(samples) * nc.samples_factor), records, seed,
                         warmup);
    }
    return 0;
  }
  if (bias) {
    for (const NoiseClass& nc : classes()) {
      if (!only.empty() && std::find(only.begin(), only.end(), nc.name) == only.end()) continue;
      biasAnalysis(nc, static_cast<std::int64_t>(static_cast<double>(samples) * nc.samples_factor), records, seed);
    }
    return 0;
  }
  std::FILE* dump = nullptr;
  if (!dump_path.empty()) {
    dump = std::fopen(dump_path.c_str(), "w");
    if (dump == nullptr) {
      std::fprintf(stderr, "bench_allan_coverage: cannot write %s\n", dump_path.c_str());
      return 2;
    }
    std::fprintf(dump,
                 "class,record,term,truth,resolved68,value68,lo68,hi68,resolved95,value95,lo95,hi95,reduced_chi2,"
                 "true_set_value,true_set_lo,true_set_hi\n");
  }
  std::printf("| class | term | truth | median est/truth | spread/half-width | cov 68.3 %% | cov 95 %% | resolved |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  std::vector<std::string> chi_lines, split_lines, selection_lines, unstated_lines;
  for (const NoiseClass& nc : classes()) {
    if (!only.empty() && std::find(only.begin(), only.end(), nc.name) == only.end()) continue;
    const auto n = static_cast<std::int64_t>(static_cast<double>(samples) * nc.samples_factor);
    // --octave: the GUI's default grid (2^k samples); else 10 per decade, the CLI's.
    const std::vector<std::int64_t> ms = octave ? octaveClusterSizes(n) : perDecadeClusterSizes(n, 10);
    const char* names[] = {"N", "B", "K", "R", "sigma_GM", "tau_m", "Q"};
    const double truth[] = {nc.spec.arw,         nc.spec.flicker_b,
                            nc.spec.rrw,         nc.ramp,
                            nc.spec.gm_sigma,    nc.spec.gm_sigma > 0.0 ? nc.spec.gm_tau_s : 0.0,
                            nc.spec.quantization};
    std::vector<TermStats> stats(7);
    // Estimate/truth of the true term set's fit: all records, and those where the term was resolved.
    std::vector<std::vector<double>> true_all(7), true_resolved(7), true_unresolved(7);
    std::vector<double> chi2;
    int misfits = 0;
    // The two acceptance counts: a model outside the curve's band without a misfit verdict, and a
    // resolved B whose floor alone (σ = 0.6643 B) lies above what some fitted point allows (its
    // EDF interval at 1 − 0.001/n, an independent check of the fit's own band).
    int band_silent = 0, floor_above = 0;
    double fit_seconds = 0.0;
    CurveCache cache(curves_dir, nc.name, seed, n, octave);
    for (int r = 0; r < records; ++r) {
      const std::vector<Point> curve = cache.curve(r, [&] {
        std::vector<double> y = nf::testing::generateNoise(nc.spec, n, seed + 7919u * static_cast<std::uint64_t>(r));
        for (std::size_t i = 0; i < y.size() && nc.ramp > 0.0; ++i)
          y[i] += nc.ramp * static_cast<double>(i) / nc.spec.rate_hz;
        return deviation(y, nc.spec.rate_hz, ms);
      });
      ModelFitOptions o;
      o.terms.gauss_markov = nc.markov_required;
      o.num_samples = n;
      o.term_penalty = penalty;
      const auto t0 = std::chrono::steady_clock::now();
      const ModelFit f68 = fitNoiseModel(curve, o);
      fit_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      o.terms.confidence = 0.95;
      const ModelFit f95 = fitNoiseModel(curve, o);
      const Term* t68[] = {&f68.fit.white_rate,  &f68.fit.bias_instability, &f68.fit.rate_random_walk,
                           &f68.fit.rate_ramp,   &f68.fit.markov_sigma,     &f68.fit.markov_tau,
                           &f68.fit.quantization};
      const Term* t95[] = {&f95.fit.white_rate,  &f95.fit.bias_instability, &f95.fit.rate_random_walk,
                           &f95.fit.rate_ramp,   &f95.fit.markov_sigma,     &f95.fit.markov_tau,
                           &f95.fit.quantization};
      for (int k = 0; k < 7; ++k) tally(stats[static_cast<std::size_t>(k)], *t68[k], *t95[k], truth[k]);
      // The fit of the true term set over the same range, without any selection.
      FitOptions truth_terms;
      truth_terms.quantization = nc.spec.quantization > 0.0;
      truth_terms.rate_ramp = nc.ramp > 0.0;
      truth_terms.white_rate = nc.spec.arw > 0.0;
      truth_terms.bias_instability = nc.spec.flicker_b > 0.0;
      truth_terms.rate_random_walk = nc.spec.rrw > 0.0;
      truth_terms.gauss_markov = nc.spec.gm_sigma > 0.0;
      truth_terms.correlated = true;
      truth_terms.num_samples = n;
      const std::vector<Point> range(curve.begin() + static_cast<std::ptrdiff_t>(f68.first),
                                     curve.begin() + static_cast<std::ptrdiff_t>(f68.last) + 1);
      const NoiseFit tf = fitNoiseTerms(range, truth_terms);
      const Term* tt[] = {&tf.white_rate,   &tf.bias_instability, &tf.rate_random_walk, &tf.rate_ramp,
                          &tf.markov_sigma, &tf.markov_tau,       &tf.quantization};
      for (int k = 0; k < 7; ++k) {
        if (!(truth[k] > 0.0) || !tt[k]->fitted) continue;
        true_all[static_cast<std::size_t>(k)].push_back(tt[k]->value / truth[k]);
        (t68[k]->resolved ? true_resolved : true_unresolved)[static_cast<std::size_t>(k)].push_back(tt[k]->value /
                                                                                                    truth[k]);
      }
      if (dump != nullptr)
        for (int k = 0; k < 7; ++k)
          std::fprintf(dump, "%s,%d,%s,%.9g,%d,%.9g,%.9g,%.9g,%d,%.9g,%.9g,%.9g,%.6g,%.9g,%.9g,%.9g\n", nc.name.c_str(),
                       r, names[k], truth[k], t68[k]->resolved ? 1 : 0, t68[k]->value, t68[k]->lo, t68[k]->hi,
                       t95[k]->resolved ? 1 : 0, t95[k]->value, t95[k]->lo, t95[k]->hi, f68.reduced_chi_square,
                       tt[k]->value, tt[k]->lo, tt[k]->hi);
      if (verbose)
        for (const std::string& w : f68.warnings)
          std::fprintf(stderr, "%s record %d: %s\n", nc.name.c_str(), r, w.c_str());
      chi2.push_back(f68.reduced_chi_square);
      misfits += f68.misfit;
      band_silent += !f68.misfit && !f68.outside_band.empty();
      if (f68.fit.bias_instability.resolved) {
        const double floor = 0.66431 * f68.fit.bias_instability.value;
        const double np = static_cast<double>(f68.last - f68.first + 1);
        bool above = false;
        for (std::size_t i = f68.first; i <= f68.last; ++i) {
          const double nu = curve[i].edf;
          above = above || floor > curve[i].deviation * std::sqrt(nu / nf::est::chiSquareQuantile(0.0005 / np, nu));
        }
        floor_above += above;
      }
    }
    for (int k = 0; k < 7; ++k) {
      const TermStats& s = stats[static_cast<std::size_t>(k)];
      const double spread = truth[k] > 0.0 && s.ratio.size() >= 5
                                ? 0.5 * (quantile(s.ratio, 0.8413) - quantile(s.ratio, 0.1587)) * truth[k]
                                : std::nan("");
      const double hw = quantile(s.half_width, 0.5);
      const int stated = records - s.unstated;
      auto coverage = [&](int covered) {
        char cell[32] = "—";
        if (stated > 0) std::snprintf(cell, sizeof cell, "%.1f %%", 100.0 * covered / stated);
        return std::string(cell);
      };
      std::printf(
          "| %s | %s | %.4g | %s | %s | %s | %s | %.1f %% |\n", nc.name.c_str(), names[k], truth[k],
          truth[k] > 0.0 && !s.ratio.empty() ? std::to_string(quantile(s.ratio, 0.5)).substr(0, 5).c_str() : "—",
          std::isfinite(spread) && hw > 0.0 ? std::to_string(spread / hw).substr(0, 4).c_str() : "—",
          coverage(s.covered68).c_str(), coverage(s.covered95).c_str(), 100.0 * s.resolved / records);
      if (s.unstated > 0) {
        char note[256];
        std::snprintf(note, sizeof note, "%s %s: no statement in %d of %d records, its coverage over the other %d",
                      nc.name.c_str(), names[k], s.unstated, records, stated);
        unstated_lines.emplace_back(note);
      }
    }
    for (int k = 0; k < 7; ++k) {
      const TermStats& s = stats[static_cast<std::size_t>(k)];
      if (!(truth[k] > 0.0)) continue;
      char split[256];
      std::snprintf(split, sizeof split, "| %s | %s | %d | %d | %d | %d |", nc.name.c_str(), names[k], s.resolved95,
                    s.resolved95_covered, records - s.resolved95, s.bound95_covered);
      split_lines.emplace_back(split);
    }
    for (int k = 0; k < 7; ++k) {
      const auto& all = true_all[static_cast<std::size_t>(k)];
      const auto& res = true_resolved[static_cast<std::size_t>(k)];
      const auto& rest = true_unresolved[static_cast<std::size_t>(k)];
      if (all.empty()) continue;
      char sel[256];
      std::snprintf(sel, sizeof sel, "| %s | %s | %.3f | %zu | %.3f | %zu | %.3f |", nc.name.c_str(), names[k],
                    quantile(all, 0.5), res.size(), res.empty() ? std::nan("") : quantile(res, 0.5), rest.size(),
                    rest.empty() ? std::nan("") : quantile(rest, 0.5));
      selection_lines.emplace_back(sel);
    }
    char line[256];
    std::snprintf(line, sizeof line, "| %s | %lld | %d | %.3g | %.3g | %.3g | %.1f %% | %d | %d | %.3f |",
                  nc.name.c_str(), static_cast<long long>(n), records, quantile(chi2, 0.5), quantile(chi2, 0.05),
                  quantile(chi2, 0.95), 100.0 * misfits / records, band_silent, floor_above, fit_seconds / records);
    chi_lines.emplace_back(line);
    std::fflush(stdout);
  }
  for (const std::string& l : unstated_lines) std::printf("%s\n", l.c_str());
  std::printf(
      "\n| class | samples | records | reduced chi2 median | 5 %% | 95 %% | misfit | outside band, no misfit | "
      "resolved B above the curve | fit [s] |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& l : chi_lines) std::printf("%s\n", l.c_str());
  std::printf("\n| class | term | resolved at 95 %% | of them covered | not resolved | bound holds truth |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const std::string& l : split_lines) std::printf("%s\n", l.c_str());
  std::printf(
      "\n| class | term | true-set fit: median est/truth, all | resolved by the fit | median | not resolved | "
      "median |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const std::string& l : selection_lines) std::printf("%s\n", l.c_str());
  if (dump != nullptr) std::fclose(dump);
  return 0;
}
