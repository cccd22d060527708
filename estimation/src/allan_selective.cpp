// The Allan fit's choice of terms as a function of the points, for intervals that hold their
// confidence given that choice (docs/allan.md, "B and K: intervals conditional on the whole
// choice"), and the two GLS helpers of the selective bounds (a term's unconstrained z, a model
// with one term held).
//
// With Σ fixed, a candidate's GLS coefficients are linear in the points and its χ² quadratic, so
// along a line y + u·v in the space of the σ̂² every candidate is a few numbers: coefficients
// b₀ + u·b₁, χ² q₀ + q₁u + q₂u², and its model at the points m₀ + u·m₁. The selection's choice at
// any u is then a cheap evaluation, and the set of u at which it is the observed one is found on a
// grid and refined by bisection. For a GLS estimate ηᵀy and v = Ση/(ηᵀΣη), the part of y that does
// not move along v is independent of the estimate, so conditional on it and on the choice the
// estimate is a normal truncated to that set (Lee, Sun, Sun & Taylor 2016, whose polyhedral lemma
// this is with the region found numerically instead of from linear inequalities).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "allan_fit_detail.h"

namespace nf::est::allan::detail {

namespace {

/// One candidate along the line.
struct CandidateLine {
  unsigned mask = 0;
  double price = 0.0;
  Eigen::VectorXd b0, b1;
  double q0 = 0.0, q1 = 0.0, q2 = 0.0;
  Eigen::VectorXd m0, m1;
  Eigen::MatrixXd x;  ///< the design, for the choice under Σ(u)
};

Eigen::MatrixXd designOf(const std::vector<Point>& range, const std::vector<int>& terms, double tau_m) {
  Eigen::MatrixXd x(static_cast<Eigen::Index>(range.size()), static_cast<Eigen::Index>(terms.size()));
  for (std::size_t i = 0; i < range.size(); ++i)
    for (std::size_t k = 0; k < terms.size(); ++k)
      x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = basis(terms[k], range[i].tau, tau_m);
  return x;
}

Eigen::VectorXd avarOf(const std::vector<Point>& range) {
  Eigen::VectorXd y(static_cast<Eigen::Index>(range.size()));
  for (std::size_t i = 0; i < range.size(); ++i)
    y(static_cast<Eigen::Index>(i)) = range[i].deviation * range[i].deviation;
  return y;
}

/// L⁻¹X with its columns scaled to unit norm (the columns span ~16 decades, beyond QR's and the
/// normal equations' comfort), and the scales; empty when a column has no norm.
struct Whitened {
  Eigen::MatrixXd a;
  Eigen::VectorXd scale;
};
std::optional<Whitened> whitened(const Eigen::TriangularView<const Eigen::MatrixXd, Eigen::Lower>& lower,
                                 const Eigen::MatrixXd& x) {
  Whitened w{lower.solve(x), {}};
  w.scale = w.a.colwise().norm().transpose();
  if ((w.scale.array() > 0.0).count() != w.scale.size()) return std::nullopt;
  w.a = w.a * w.scale.cwiseInverse().asDiagonal();
  return w;
}

/// The terms of `f` that are fitted and > 0 (a Markov term only with its τ_m), but `except`.
std::vector<int> positiveTermsOf(const NoiseFit& f, int except) {
  std::vector<int> cols;
  for (int u = 0; u < kNumTerms; ++u) {
    if (u == except || !(f.*kTermMember[u]).fitted || !((f.*kTermMember[u]).value > 0.0)) continue;
    if (u == kGM && !(f.markov_tau.value > 0.0)) continue;
    cols.push_back(u);
  }
  return cols;
}

/// `region` (from the choice under a held Σ) with the edges of its interval that holds u = 0
/// found again under `choice_at`: from each edge outwards in steps of span/48 while the choice
/// stays, then by bisection; an interval the moved edge reaches joins it.
std::vector<Interval> withHomeEdgesRefound(std::vector<Interval> region, double span, unsigned chosen,
                                           const std::function<unsigned(double)>& choice_at) {
  std::size_t home = region.size();
  for (std::size_t k = 0; k < region.size(); ++k)
    if (region[k].lo <= 0.0 && region[k].hi >= 0.0) home = k;
  if (home == region.size()) return region;
  const double step = span / 48.0;
  auto refined = [&](double held_edge, double sign) {
    if (!std::isfinite(held_edge)) return held_edge;
    double inside = 0.0, outside = held_edge;
    if (choice_at(held_edge + sign * 1e-3 * step) == chosen) {
      inside = held_edge;
      for (double u = held_edge + sign * step;; u += sign * step) {
        if (std::abs(u) > span) return sign * kInfinity;
        if (choice_at(u) != chosen) {
          outside = u;
          break;
        }
        inside = u;
      }
    }
    for (int it = 0; it < 16; ++it) {
      const double mid = 0.5 * (inside + outside);
      (choice_at(mid) == chosen ? inside : outside) = mid;
    }
    return 0.5 * (inside + outside);
  };
  Interval mine{refined(region[home].lo, -1.0), refined(region[home].hi, +1.0)};
  std::vector<Interval> out;
  for (std::size_t k = 0; k < region.size(); ++k) {
    if (k == home) continue;
    if (region[k].hi < mine.lo || region[k].lo > mine.hi) {
      out.push_back(region[k]);
      continue;
    }
    mine.lo = std::min(mine.lo, region[k].lo);  // an interval the moved edge reached joins it
    mine.hi = std::max(mine.hi, region[k].hi);
  }
  out.push_back(mine);
  std::sort(out.begin(), out.end(), [](const Interval& a, const Interval& b) { return a.lo < b.lo; });
  return out;
}

}  // namespace

std::vector<Interval> selectionRegion(const std::vector<Point>& range, const SelectionRule& rule,
                                      const Eigen::VectorXd& v, unsigned chosen, double span) {
  const auto lower = rule.chol_lower->triangularView<Eigen::Lower>();
  const Eigen::VectorXd y0 = avarOf(range);
  const Eigen::VectorXd w0 = lower.solve(y0), wv = lower.solve(v);
  std::vector<CandidateLine> lines;
  for (std::size_t c = 0; c < rule.masks.size(); ++c) {
    std::vector<int> terms;
    for (std::size_t j = 0; j < rule.allowed.size(); ++j)
      if (rule.masks[c] & (1u << j)) terms.push_back(rule.allowed[j]);
    const Eigen::MatrixXd x = designOf(range, terms, rule.tau_m[c]);
    const std::optional<Whitened> w = whitened(lower, x);
    if (!w) continue;
    const Eigen::MatrixXd& a = w->a;
    const Eigen::VectorXd& scale = w->scale;
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
    CandidateLine l;
    l.mask = rule.masks[c];
    l.price = rule.price[c];
    const Eigen::VectorXd s0 = qr.solve(w0), s1 = qr.solve(wv);
    const Eigen::VectorXd r0 = w0 - a * s0, r1 = wv - a * s1;
    l.b0 = s0.cwiseQuotient(scale);
    l.b1 = s1.cwiseQuotient(scale);
    l.q0 = r0.squaredNorm();
    l.q1 = 2.0 * r0.dot(r1);
    l.q2 = r1.squaredNorm();
    l.m0 = x * l.b0;
    l.m1 = x * l.b1;
    l.x = x;
    lines.push_back(std::move(l));
  }
  // fitNoiseModel's `select`: the best score among the candidates whose coefficients are all > 0
  // (one with a coefficient ≤ 0 is, under NNLS, the fit of a smaller candidate), and among them
  // the best that stays inside the curve's band if any does. `fitted(line, f)` puts a
  // candidate's model and score at u into f, false where it has no fit or a coefficient ≤ 0; f is
  // reused across the candidates, as this runs a few hundred times per region.
  const auto np = y0.size();
  struct AtShift {
    Eigen::VectorXd model;
    double score = 0.0;
  };
  AtShift f;
  auto choose = [&](double u, auto&& fitted, const Eigen::VectorXd* band_lo = nullptr,
                    const Eigen::VectorXd* band_hi = nullptr) {
    unsigned best = 0, best_inside = 0;
    double best_score = kInfinity, best_inside_score = kInfinity;
    for (const CandidateLine& l : lines) {
      if (!fitted(l, f)) continue;
      if (f.score < best_score) {
        best_score = f.score;
        best = l.mask;
      }
      if (!(f.score < best_inside_score)) continue;
      bool inside = true;
      for (Eigen::Index i = 0; i < np && inside; ++i) {
        const double data = y0(i) + u * v(i);
        const auto ii = static_cast<std::size_t>(i);
        const double lo = band_lo != nullptr ? (*band_lo)(i) : rule.band_lo_factor[ii];
        const double hi = band_hi != nullptr ? (*band_hi)(i) : rule.band_hi_factor[ii];
        inside = f.model(i) >= data * lo && f.model(i) <= data * hi;
      }
      if (inside) {
        best_inside_score = f.score;
        best_inside = l.mask;
      }
    }
    return best_inside != 0 ? best_inside : best;
  };
  // Under the fixed Σ every candidate's fit is linear in u and its χ² quadratic.
  auto choice = [&](double u) {
    return choose(u, [&](const CandidateLine& l, AtShift& at) {
      if (((l.b0 + u * l.b1).array() <= 0.0).any()) return false;
      at.model = l.m0 + u * l.m1;
      at.score = l.q0 + u * (l.q1 + u * l.q2) + l.price;
      return true;
    });
  };
  if (choice(0.0) != chosen) return {};
  // A grid of 241 shifts over ±span, its changes refined by bisection: a region narrower than a
  // grid step (span/120) between two grid points of the same choice is missed, a mass of < 1 %
  // of a σ at span = 12σ.
  constexpr int kHalf = 120;
  auto at = [&](int j) { return span * static_cast<double>(j - kHalf) / kHalf; };
  auto edge = [&](double inside_u, double outside_u) {
    for (int it = 0; it < 40; ++it) {
      const double mid = 0.5 * (inside_u + outside_u);
      (choice(mid) == chosen ? inside_u : outside_u) = mid;
    }
    return 0.5 * (inside_u + outside_u);
  };
  std::vector<Interval> region;
  bool open = choice(at(0)) == chosen;
  double start = -kInfinity;
  for (int j = 1; j <= 2 * kHalf; ++j) {
    const bool in = j == kHalf || choice(at(j)) == chosen;
    if (in && !open) start = edge(at(j), at(j - 1));
    if (!in && open) region.push_back({start, edge(at(j - 1), at(j))});
    open = in;
  }
  if (open) region.push_back({start, kInfinity});
  if (rule.moving == nullptr) return region;

  // The comparison's Σ is computed from the points, and moves with them: where the shift raises
  // the long-τ points, the reference model's K and the variances there rise, and the choice turns
  // later than under the Σ of u = 0. With Σ held, the region of the unresolved MEMS K records ended
  // up to 1.5 σ short of where fitNoiseModel's own choice on the shifted points turns, and their
  // bounds held the truth in 83 % at 68.3 %. The edges of the region that holds 0 are found again
  // under Σ(u) and the band at u: from the held-Σ edge, outwards in steps while the choice stays,
  // then by bisection.
  const MovingComparison& mc = *rule.moving;
  const Eigen::VectorXd band_lo0 = Eigen::Map<const Eigen::VectorXd>(rule.band_lo_factor.data(), np);
  const Eigen::VectorXd band_hi0 = Eigen::Map<const Eigen::VectorXd>(rule.band_hi_factor.data(), np);
  auto moving = [&](double u) -> unsigned {
    const Eigen::LLT<Eigen::MatrixXd> llt(mc.sigma + u * mc.sigma_slope + u * u * mc.sigma_curvature);
    if (llt.info() != Eigen::Success) return choice(u);  // Σ(u) left the PD cone: held Σ
    const Eigen::MatrixXd l_u = llt.matrixL();
    const auto lower_u = l_u.triangularView<Eigen::Lower>();
    const Eigen::VectorXd y = y0 + u * v;
    const Eigen::VectorXd w = lower_u.solve(y);
    const Eigen::VectorXd band_lo = band_lo0 + u * mc.band_lo_slope + u * u * mc.band_lo_curvature;
    const Eigen::VectorXd band_hi = band_hi0 + u * mc.band_hi_slope + u * u * mc.band_hi_curvature;
    return choose(
        u,
        [&](const CandidateLine& l, AtShift& at) {
          const std::optional<Whitened> wx = whitened(lower_u, l.x);
          if (!wx) return false;
          const Eigen::VectorXd s_u = wx->a.colPivHouseholderQr().solve(w);
          const Eigen::VectorXd b = s_u.cwiseQuotient(wx->scale);
          if ((b.array() <= 0.0).any()) return false;
          at.model = l.x * b;
          at.score = (w - wx->a * s_u).squaredNorm() + l.price;
          return true;
        },
        &band_lo, &band_hi);
  };
  return withHomeEdgesRefound(std::move(region), span, chosen, moving);
}

Contrast glsContrast(const std::vector<Point>& range, const std::vector<int>& terms, double tau_m, int t,
                     const Eigen::MatrixXd& chol_lower) {
  const auto k = static_cast<Eigen::Index>(std::find(terms.begin(), terms.end(), t) - terms.begin());
  const Eigen::MatrixXd x = designOf(range, terms, tau_m);
  const auto lower = chol_lower.triangularView<Eigen::Lower>();
  Contrast out;
  const std::optional<Whitened> w = whitened(lower, x);
  if (k >= x.cols() || !w) return out;
  const Eigen::MatrixXd& a = w->a;
  const Eigen::VectorXd& scale = w->scale;
  const Eigen::MatrixXd g = (a.transpose() * a).inverse();
  if (!(g(k, k) > 0.0) || !std::isfinite(g(k, k))) return out;
  const Eigen::VectorXd coefficients = g * a.transpose() * lower.solve(avarOf(range));
  out.estimate = coefficients(k) / scale(k);
  out.sd = std::sqrt(g(k, k)) / scale(k);
  // Σ η/(ηᵀΣη) = X G e_t / G_tt: a change of the points shaped like the model, t's coefficient
  // moved by one and the others by their regression on it.
  out.direction = (x * scale.cwiseInverse().asDiagonal()) * g.col(k) * (scale(k) / g(k, k));
  return out;
}

double unconstrainedZ(const std::vector<Point>& range, const NoiseFit& f, int t, const Eigen::MatrixXd& l) {
  const double tau_m = f.markov_tau.value > 0.0 ? f.markov_tau.value : 1.0;
  std::vector<int> cols = positiveTermsOf(f, t);
  if (t == kGM && !(f.markov_tau.value > 0.0)) return 0.0;
  cols.push_back(t);
  const auto nc = static_cast<Eigen::Index>(cols.size());
  const auto lower = l.triangularView<Eigen::Lower>();
  const std::optional<Whitened> w = whitened(lower, designOf(range, cols, tau_m));
  if (!w) return 0.0;
  const Eigen::VectorXd b = lower.solve(avarOf(range));
  const Eigen::MatrixXd normal = w->a.transpose() * w->a;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(normal);
  const Eigen::VectorXd x = ldlt.solve(w->a.transpose() * b);
  const Eigen::VectorXd e = Eigen::VectorXd::Unit(nc, nc - 1);
  const double var = e.dot(ldlt.solve(e));
  if (!(var > 0.0) || !std::isfinite(var)) return 0.0;
  return x(nc - 1) / std::sqrt(var);
}

NoiseFit heldAt(const std::vector<Point>& range, NoiseFit f, int t, double value, const Eigen::MatrixXd& l) {
  const double tau_m = f.markov_tau.value > 0.0 ? f.markov_tau.value : 1.0;
  (f.*kTermMember[t]).value = value;
  const std::vector<int> cols = positiveTermsOf(f, t);
  if (cols.empty()) return f;
  const auto lower = l.triangularView<Eigen::Lower>();
  const std::optional<Whitened> w = whitened(lower, designOf(range, cols, tau_m));
  if (!w) return f;
  // The points less the held term's share.
  const Eigen::VectorXd rest = avarOf(range) - coefficientFromTerm(t, value) * designOf(range, {t}, tau_m).col(0);
  const Eigen::VectorXd b = lower.solve(rest);
  const Eigen::VectorXd x = (w->a.transpose() * w->a).ldlt().solve(w->a.transpose() * b).cwiseQuotient(w->scale);
  for (std::size_t k = 0; k < cols.size(); ++k) {
    const int u = cols[k];
    (f.*kTermMember[u]).value = termFromCoefficient(u, std::max(0.0, x(static_cast<Eigen::Index>(k))));
  }
  return f;
}

double scoreRuleFixedPoint(double start, const std::function<std::optional<double>(double)>& g,
                           const std::function<double(double)>& tolerance) {
  double held = start;
  std::optional<double> next = g(held);
  for (int pass = 0; pass < 3 && next; ++pass) {
    if (std::abs(*next - held) <= tolerance(held)) return *next;
    const std::optional<double> after = g(*next);
    if (!after) return *next;
    if ((*next > held) != (*after > *next)) {
      // g(L) − L changes sign between `held` and `*next`: > 0 at `rising`, < 0 at `falling`.
      double rising = *next > held ? held : *next, falling = *next > held ? *next : held;
      for (int it = 0; it < 4; ++it) {
        const double mid = 0.5 * (rising + falling);
        const std::optional<double> gm = g(mid);
        if (!gm) break;
        (*gm > mid ? rising : falling) = mid;
      }
      return 0.5 * (rising + falling);
    }
    held = *next;
    next = after;
  }
  return next ? *next : held;
}

}  // namespace nf::est::allan::detail
