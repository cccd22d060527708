// What the chosen model says about the terms it left out (docs/allan.md, "How intervals and χ² are
// computed"): their upper bounds, a Markov bump the data do not rule out, and a resolved ramp's
// interval at the RRW the data allow.

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "allan_fit_detail.h"
#include "allan_model_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan::detail {

// Every allowed term left out: not resolved, with the bound of the chosen model plus that term.
void unresolvedBounds(ModelSearch& s, const ChosenModel& chosen, const ConditionalTerms& done,
                      const std::array<double, kNumTerms>& curve_bound, ModelFit& out) {
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  for (std::size_t j = 0; j < s.allowed.size(); ++j) {
    if (chosen.best & (1u << j)) continue;
    const int t = s.allowed[j];
    Term bound{};
    bound.fitted = true;
    bound.resolved = false;
    if (done.conditioned[static_cast<std::size_t>(t)]) {
      bound.hi = done.bound[static_cast<std::size_t>(t)];
    } else if (s.paramsOf(chosen.best | (1u << j)) < s.np) {
      // An upper bound is one-sided, and it is stated only where the selection left the term out,
      // which it does when the term's z = ĉ/s in the chosen model plus the term is below
      // a = sqrt(its price): the bound is conditional on that. Selective inference for a
      // one-dimensional selection (Lee, Sun, Sun & Taylor 2016): the bound U is the mean at which
      // the observed z is the (1 − c) quantile of the normal truncated to z < a,
      //   Φ(z − U/s) / Φ(a − U/s) = 1 − c.
      // The plain one-sided ĉ + Φ⁻¹(c)·s held the truth in 38 % (FOG K) to 54 % (MEMS K) of the
      // unresolved records at 68.3 %: they are the records where the term came out low. A clamped
      // coefficient takes the z of its unconstrained fit.
      // At scale 1: under a misfit final_chol carries the model-error floor, the misfit's
      // widening.
      const FitOptions with_t = s.optionsFor(chosen.best | (1u << j));
      const double z_ref = std::sqrt(chiSquareQuantile(s.base.confidence, 1.0));
      const double a = std::sqrt(s.costOf(chosen.best | (1u << j)) - s.costOf(chosen.best));
      auto selective_hi = [&](const NoiseFit& f, const Eigen::MatrixXd& l) {
        const Term& term = f.*kTermMember[t];
        if (!std::isfinite(term.hi)) return kInfinity;
        const double c_hat = coefficientFromTerm(t, term.value);
        const double sd = (coefficientFromTerm(t, term.hi) - c_hat) / z_ref;
        if (!(sd > 0.0)) return term.hi;
        // A clamped coefficient: the z the data gave it without the constraint (z = 0 instead
        // made the bound hold K in 80 of 82 unresolved short MEMS records at 68.3 %). Not under a
        // misfit: there the model is rejected, and how far below 0 it puts a term measures the
        // other terms' overshoot, not the term (the 50-s cycle's Markov bump put B's z so far
        // below 0 that its bound was 0 under a 30 deg/h floor); the clamp's z = 0 stays.
        const double z = c_hat > 0.0     ? c_hat / sd
                         : chosen.misfit ? 0.0
                                         : std::min(0.0, unconstrainedZ(s.range, f, t, l));
        return termFromCoefficient(t, sd * selectiveUpperBound(z, a, s.base.confidence));
      };
      NoiseFit with = fitWith(s.range, with_t, weightingOf(chosen.final_chol));
      bound.hi = selective_hi(with, chosen.final_chol);
      // The bound is where the data would reject the term's value, and a noise term's value sets
      // the variance of the estimates it dominates: Σ is taken at the model with the term at its
      // bound (the score interval's rule, as Wilson's for a proportion), not at the chosen model,
      // which lacks it. With Σ from a model without K, the bound of an RRW that the selection did
      // not take held its truth in 24 of 41 MEMS records at 95 %. A fixed point, a few passes (the
      // bound grows with its own Σ, less than in proportion). The other terms keep their fit at
      // the chosen model's Σ (with them re-fitted under the bound, Σ would be a little smaller).
      // A bump's σ_GM too (this rule alone: FOG + Markov σ_GM left out held its truth in 91.3 % at
      // 95 %, 89.3 % with Σ at the chosen model), where its conditional bound could not be had.
      if (!chosen.misfit && (t == kB || t == kK || t == kGM)) {
        for (int pass = 0; pass < 4 && std::isfinite(bound.hi) && bound.hi > 0.0; ++pass) {
          NoiseFit at = with;
          (at.*kTermMember[t]).value = bound.hi;
          const Eigen::MatrixXd l = s.factorOf(at);
          const double next = selective_hi(fitWith(s.range, with_t, weightingOf(l)), l);
          const bool settled = std::abs(next - bound.hi) <= 0.005 * bound.hi;
          bound.hi = std::max(bound.hi, next);
          if (settled) break;
        }
      }
    } else {
      bound.hi = kInfinity;
    }
    bound.hi = std::min(bound.hi, curve_bound[static_cast<std::size_t>(t)]);
    *slots[t] = bound;
  }
}

void allowForBump(ModelSearch& s, const ChosenModel& chosen, ModelFit& out) {
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  // A Markov bump the selection left out but the data do not rule out. It is charged two
  // parameters (σ_GM and its searched τ_m), and a bump between the floor and the rise at the
  // curve's own level is seldom worth that: in FOG + Markov records the selection took it for B in
  // half, with B 2.5 times its truth and its interval holding it in 1 of 53 at 95 %. The bump is
  // tested as one term, against the chosen model with B and K free under that model's own Σ, at
  // the price any single term pays: where its χ² drop beats that price, B's, K's and σ_GM's
  // intervals are joined with those of the model with the bump (their linearised intervals, whose
  // normal matrix holds the τ_m column). Without a bump this test passes in 1–3.5 % of records.
  if (!chosen.misfit && s.bit_gm < s.allowed.size() && !(chosen.best & (1u << s.bit_gm)) &&
      !(chosen.excluded & (1u << s.bit_gm))) {
    unsigned without_bump = chosen.best;
    for (const std::size_t j : {s.bit_b, s.bit_k})
      if (j < s.allowed.size() && !(chosen.excluded & (1u << j))) without_bump |= 1u << j;
    const unsigned with_bump = without_bump | (1u << s.bit_gm);
    if (s.fitsPoints(with_bump)) {
      const double drop = s.nestedDrop(without_bump, with_bump);
      if (drop > s.penalty) {
        const NoiseFit bump = s.fitUnder(with_bump, s.ownSigma(with_bump));
        if (bump.markov_sigma.value > 0.0) {
          for (const int t : {kB, kK, kGM}) {
            const Term& in_bump = bump.*kTermMember[t];
            if (!in_bump.fitted || !std::isfinite(in_bump.hi)) continue;
            slots[t]->lo = std::min(slots[t]->lo, in_bump.lo);
            slots[t]->hi = std::max(slots[t]->hi, in_bump.hi);
          }
          out.markov_not_ruled_out = true;
          out.warnings.push_back(fmt::format(
              "a Gauss-Markov bump is not ruled out (sigma {:.3g} at tau_m {:.3g} s; its chi-square drop {:.3g} "
              "beats one term's price {:.3g}, not the two the selection charges a Markov term): the intervals of "
              "bias_instability, rrw and markov_sigma allow for it",
              bump.markov_sigma.value, bump.markov_tau.value, drop, s.penalty));
        }
      }
    }
  }
}

void rampAtRrwBound(ModelSearch& s, const ChosenModel& chosen, ModelFit& out) {
  // A resolved ramp's variance is its cross term with the noise (docs/allan.md, "The covariance of
  // the estimates"), which carries the rate's drift over the record and so scales with the RRW:
  // with Σ at K's estimate, R is as precise as K is small, and where R takes the whole rise K comes
  // out near 0 and R's interval shrinks to a few per cent (five of eight 95 % misses in 40 MEMS +
  // ramp records). K is a nuisance parameter of R's Σ whose value the data leave open up to K's own
  // upper end at the same confidence (its bound, or its interval's hi if resolved): R's interval
  // is the union of those at each K in [0, K_hi] (the projection of the joint confidence set onto
  // R), and as R's half-width grows with K that union is the interval at Σ of the model with both,
  // K held at K_hi and the other terms re-solved given it, joined with the one already given. With
  // R left at its fit instead, that model lies above the curve at long τ and its Σ is too large
  // everywhere (R covered 99 % at 95 % of 200 records, its lower end 0 in half).
  if (!chosen.misfit && s.bit_r < s.allowed.size() && s.bit_k < s.allowed.size() && (chosen.best & (1u << s.bit_r)) &&
      out.fit.rate_ramp.resolved && !(chosen.excluded & (1u << s.bit_k)) &&
      s.fitsPoints(chosen.best | (1u << s.bit_k))) {
    const double k_hi = std::max(out.fit.rate_random_walk.value, out.fit.rate_random_walk.hi);
    if (std::isfinite(k_hi) && k_hi > 0.0) {
      const FitOptions both = s.optionsFor(chosen.best | (1u << s.bit_k));
      NoiseFit at = fitWith(s.range, both, weightingOf(chosen.final_chol));
      if (k_hi > at.rate_random_walk.value) at = heldAt(s.range, at, kK, k_hi, chosen.final_chol);
      const Eigen::MatrixXd l = s.factorOf(at);
      const Term r_at = fitWith(s.range, both, weightingOf(l)).rate_ramp;
      if (std::isfinite(r_at.hi) && r_at.hi > 0.0) {
        out.fit.rate_ramp.lo = std::min(out.fit.rate_ramp.lo, r_at.lo);
        out.fit.rate_ramp.hi = std::max(out.fit.rate_ramp.hi, r_at.hi);
      }
    }
  }
}

}  // namespace nf::est::allan::detail
