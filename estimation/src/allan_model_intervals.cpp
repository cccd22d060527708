// The intervals of the chosen model's terms (docs/allan.md, "How intervals and χ² are computed"):
// B, K and σ_GM (chosen or left out) conditional on the whole choice where the selection can be
// emulated, the model-averaged selective interval for the rest, and the partner rule of B and K.

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "allan_fit_detail.h"
#include "allan_model_detail.h"
#include "nf/estimation/statistics.h"

namespace nf::est::allan::detail {

// B and K conditional on the whole choice (docs/allan.md, "B and K: intervals conditional on
// the whole choice"): the term's coefficient in the chosen model with both, its GLS estimate a
// normal truncated to the shifts at which the selection chooses what it chose
// (allan_selective.cpp). The rules of averagedIntervals held FOG B in 60 % and MEMS K in 82 % at 68.3 %; they
// stand under a misfit and where the rule does not reproduce the choice; where it does, they are
// not computed for B and K.
ConditionalTerms conditionalIntervals(ModelSearch& s, const ChosenModel& chosen, ModelFit& out) {
  ConditionalTerms done;
  if (chosen.misfit) return done;
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  SelectionRule rule = s.selectionRule(0);
  bool ramp_left_out = false;  // the choice was the ramp test's: the rule without R reproduces it
  // The model whose coefficients the intervals are of: the chosen one with B and K, and with the
  // Markov term as well for the bound of a σ_GM the choice left out (its τ_m from that model's fit).
  struct Target {
    std::vector<int> terms;
    NoiseFit fit;
    double tau_m = 1.0;
    double k_hi = 0.0;
    // How the comparison's Σ and band move along a term's line, once per term: the score rule's
    // passes change the line's direction only through Σ of the distribution, and by little.
    std::map<int, std::optional<MovingComparison>> moving;
  };
  // τ_m is the chosen model's where it has the Markov term, else that of the target's own fit.
  const bool chose_bump = s.bit_gm < s.allowed.size() && (chosen.best & (1u << s.bit_gm));
  auto target_of = [&](unsigned mask) -> std::optional<Target> {
    if (!s.fitsPoints(mask)) return std::nullopt;
    Target target;
    for (std::size_t j = 0; j < s.allowed.size(); ++j)
      if (mask & (1u << j)) target.terms.push_back(s.allowed[j]);
    target.fit = fitWith(s.range, s.optionsFor(mask), weightingOf(chosen.final_chol));
    if (chose_bump) {
      target.tau_m = out.fit.markov_tau.value > 0.0 ? out.fit.markov_tau.value : 1.0;
    } else if (s.bit_gm < s.allowed.size() && (mask & (1u << s.bit_gm))) {
      if (!(target.fit.markov_sigma.value > 0.0 && target.fit.markov_tau.value > 0.0)) return std::nullopt;
      target.tau_m = target.fit.markov_tau.value;
    }
    // B's Σ at the RRW the data allow. Σ scales with the model's σ⁴, and where the long-τ points
    // came out low the fitted K is low with them: Σ is then small where B's evidence lies, and
    // B's limits with it. In 200 tactical FOG records (seed 20261224), the one-sided 95 % bound of
    // B's GLS estimate held the truth in 95.0 % under the true Σ but in 92.0 % under Σ of the
    // fitted model; with K at its upper end in that Σ, 94.5 % (and at 68.3 %: 63.5, 63.0 and
    // 65.5 %). K is a nuisance parameter of B's Σ, as of a ramp's (allan_model_bounds.cpp). With
    // the selection's truncation on top, this errs wide where K is weakly determined (the FOG's B
    // held its truth in 74.5 / 97.5 % of the benchmark's records, against 70.5 / 92.0 % before;
    // 67.0 / 92.5 % without it under an early version of the region that follows Σ).
    if (s.bit_k < s.allowed.size() && std::isfinite(target.fit.rate_random_walk.hi))
      target.k_hi = std::max(target.fit.rate_random_walk.value, target.fit.rate_random_walk.hi);
    return target;
  };
  struct Conditional {
    double estimate, sd;
    std::vector<Interval> support;
  };
  auto conditional = [&](Target& target, int t, const Eigen::MatrixXd& l_dist) -> std::optional<Conditional> {
    const Contrast c = glsContrast(s.range, target.terms, target.tau_m, t, l_dist);
    if (!(c.sd > 0.0 && std::isfinite(c.sd) && std::isfinite(c.estimate))) return std::nullopt;
    auto known = target.moving.find(t);
    if (known == target.moving.end()) {
      std::optional<MovingComparison> along = s.movingAlong(c.direction, 2.0 * c.sd);
      if (!along) along = s.movingAlong(c.direction, 0.5 * c.sd);
      known = target.moving.emplace(t, std::move(along)).first;
    }
    const MovingComparison* moving_along_t = known->second ? &*known->second : nullptr;
    rule.moving = moving_along_t;
    std::vector<Interval> region = selectionRegion(s.range, rule, c.direction, chosen.best, 12.0 * c.sd);
    if (region.empty() && !ramp_left_out && s.bit_r < s.allowed.size() && !(chosen.best & (1u << s.bit_r))) {
      ramp_left_out = true;
      rule = s.selectionRule(1u << s.bit_r);
      rule.moving = moving_along_t;
      region = selectionRegion(s.range, rule, c.direction, chosen.best, 12.0 * c.sd);
    }
    if (region.empty()) return std::nullopt;
    for (Interval& i : region) {
      i.lo += c.estimate;
      i.hi += c.estimate;
    }
    return Conditional{c.estimate, c.sd, std::move(region)};
  };
  auto sigma_for = [&](const Target& target, int t, NoiseFit m) {
    if (t == kB && target.k_hi > m.rate_random_walk.value) m.rate_random_walk.value = target.k_hi;
    return s.factorOf(m);
  };
  // The limit where the observed estimate's conditional CDF is p, under Σ at the model with
  // the term at that limit and the others re-solved (the score rule): the fixed point
  // L = g(L) of g(L), the limit under Σ at L, from Σ of the model with both. Guards
  // (docs/allan.md): the term is held at no more than what the curve allows for it alone,
  // where near a region's edge the passes ran away (a 95 % MEMS K bound 1800 times its truth);
  // and where two passes straddle the fixed point (a plain iteration alternated between two
  // values) it is found by bisection between them.
  auto limit = [&](Target& target, int t, double p) -> std::optional<double> {
    const double allows = s.curveAllows(t, target.tau_m);
    double sd = 0.0;
    auto limit_under = [&](const Eigen::MatrixXd& l) -> std::optional<double> {
      const std::optional<Conditional> c = conditional(target, t, l);
      if (!c) return std::nullopt;
      sd = c->sd;
      return std::clamp(truncatedNormalMeanAt(c->estimate, c->sd, c->support, p), 0.0, allows);
    };
    auto g = [&](double held) -> std::optional<double> {
      return limit_under(
          sigma_for(target, t, heldAt(s.range, target.fit, t, termFromCoefficient(t, held), chosen.final_chol)));
    };
    const std::optional<double> at = limit_under(sigma_for(target, t, target.fit));
    if (!at) return std::nullopt;
    return scoreRuleFixedPoint(*at, g, [&](double held) { return 0.005 * std::max(held, sd); });
  };
  // The value stays the chosen model's, the model that follows the curve (with the conditional
  // median instead, the model drawn left the curve's band in 28 % of FOG and MEMS fits); said
  // when it lies outside the interval, rather than the interval stretched to it (that took
  // MEMS B to 77.5 % at 68.3 %).
  auto say_if_outside = [&](const char* name, const Term& term, std::size_t partner) {
    if (term.value >= term.lo && term.value <= term.hi) return;
    const bool partner_left_out = partner < s.allowed.size() && !(chosen.best & (1u << partner));
    out.value_outside_interval.emplace_back(name);
    out.warnings.push_back(
        std::string(name) + " " + formatNumber(term.value) + " lies outside its interval [" + formatNumber(term.lo) +
        ", " + formatNumber(term.hi) + "]: the value is the chosen model's; the interval " +
        (partner_left_out ? "also allows for " + std::string(kTermName[s.allowed[partner]]) +
                                ", which the selection left out but the data do not rule out"
                          : std::string("allows for the selection, which took the term where it came out high")));
  };
  const double alpha = 1.0 - s.base.confidence;
  unsigned with_floor_and_rise = chosen.best;
  for (const std::size_t j : {s.bit_b, s.bit_k})
    if (j < s.allowed.size()) with_floor_and_rise |= 1u << j;
  if (std::optional<Target> target = target_of(with_floor_and_rise)) {
    // σ_GM as B and K: a bump chosen without B takes the floor's share (FOG + Markov records:
    // σ_GM 1.1 times its truth, its interval in the chosen model holding it in 25 % at 68.3 %).
    for (const std::size_t j : {s.bit_b, s.bit_k, s.bit_gm}) {
      if (j >= s.allowed.size() || (j == s.bit_gm && !(chosen.best & (1u << j)))) continue;
      const int t = s.allowed[j];
      if (chosen.best & (1u << j)) {
        Term& term = *slots[t];
        const std::optional<double> lo = limit(*target, t, 1.0 - 0.5 * alpha);
        const std::optional<double> hi = limit(*target, t, 0.5 * alpha);
        // An upper limit at 0: the points sit at the edge of the region where this choice is
        // made, and given it they are unlikely for any θ ≥ 0 (at most α/2 of the records with
        // θ ≥ 0; 5 of 101 resolved B and K of the FOG records at 68.3 %). [0, 0] would read as
        // "resolved at 0", so the rules of averagedIntervals stand there.
        if (!lo || !hi || !(*hi > 0.0)) continue;
        term.lo = termFromCoefficient(t, *lo);
        term.hi = termFromCoefficient(t, *hi);
        done.conditioned[static_cast<std::size_t>(t)] = true;
        const std::size_t partner = j == s.bit_b ? s.bit_k : s.bit_b;
        say_if_outside(kTermName[t], term, partner);
        // τ_m is not linear in the points: its interval is the linearised one of the model
        // with B and K, whose normal matrix holds the τ_m column (in the chosen model it held the
        // truth in 44 % of those records at 68.3 %).
        if (t == kGM && std::isfinite(target->fit.markov_tau.hi) && target->fit.markov_tau.hi > 0.0) {
          out.fit.markov_tau.lo = target->fit.markov_tau.lo;
          out.fit.markov_tau.hi = target->fit.markov_tau.hi;
          say_if_outside("markov_tau", out.fit.markov_tau, partner);
        }
        continue;
      }
      const std::optional<double> bound = limit(*target, t, alpha);
      if (!bound) continue;
      done.bound[static_cast<std::size_t>(t)] = termFromCoefficient(t, *bound);
      done.conditioned[static_cast<std::size_t>(t)] = true;
    }
  }
  // A σ_GM the choice left out, as B and K: its coefficient in the model with the bump, the floor
  // and the rise (τ_m at that model's fit), truncated to the shifts at which the choice is still
  // the same. In FOG + Markov records the selection left the bump out in half and took it for a
  // floor; the bound of its z in the chosen model plus the bump alone (unresolvedBounds) held the
  // truth in 92 of 103 such records at 95 % (64.1 % at 68.3 %), missing by a few per cent where the
  // floor had taken the bump's share. Conditional on the whole choice: 102 of 103 (74.8 %).
  if (s.bit_gm < s.allowed.size() && !chose_bump && !(chosen.excluded & (1u << s.bit_gm))) {
    if (std::optional<Target> target = target_of(with_floor_and_rise | (1u << s.bit_gm))) {
      if (const std::optional<double> bound = limit(*target, kGM, alpha)) {
        done.bound[kGM] = termFromCoefficient(kGM, *bound);
        done.conditioned[kGM] = true;
      }
    }
  }
  return done;
}

void averagedIntervals(ModelSearch& s, const ChosenModel& chosen, const ConditionalTerms& done, ModelFit& out) {
  const std::array<Term*, kNumTerms> slots = termsOf(out.fit);
  // A resolved term's interval carries the uncertainty of the selection, in two parts.
  // (1) Which model: the model-averaged tail-area interval (MATA, Turek & Fletcher 2012) over
  // the candidates that hold the term, each weighted by exp(−Δscore/2) with the selection's own
  // score (Burnham & Anderson 2002): a term that another term may stand in for (K for a barely
  // visible floor in FOG records) takes that candidate's estimate into its interval. (2) That
  // it was selected: in each candidate the term is there because its χ² drop z² = (ĉ/s)² beat
  // its price a², so its tail is that of the normal truncated to z > a (Lee, Sun, Sun & Taylor
  // 2016; the same rule as the unresolved bound's z < a). Without (2), B was resolved in FOG only
  // where it came out high (16 of 38 resolved records held the truth at 68.3 %, z mean +1.4).
  // Before, (1) was the unconditional σ of Buckland, Burnham & Augustin (1997), which counts
  // each candidate without the term as an estimate 0: K's intervals came out 2–3× the spread of
  // its estimates and covered 76–89 % at 68.3 %.
  struct Candidate {
    double score;
    unsigned mask;
    NoiseFit fit;
  };
  std::vector<Candidate> candidates;
  for (unsigned mask = 1; mask <= s.full; ++mask) {
    if ((mask & s.required) != s.required || (mask & chosen.excluded) != 0 || !s.fitsPoints(mask)) continue;
    NoiseFit f = mask == chosen.best ? out.fit : s.fitUnder(mask, chosen.final_chol);
    if (!s.allPositive(mask, f)) continue;  // the same fit as a smaller subset
    candidates.push_back({f.chi_square + s.costOf(mask), mask, f});
  }
  const double z_ref = std::sqrt(chiSquareQuantile(s.base.confidence, 1.0));
  for (std::size_t j = 0; j < s.allowed.size(); ++j) {
    const int t = s.allowed[j];
    if (!(chosen.best & (1u << j)) || done.conditioned[static_cast<std::size_t>(t)]) continue;
    std::vector<SelectedEstimate> evidence;
    bool unbounded = false;
    for (const Candidate& k : candidates) {
      if (!(k.mask & (1u << j))) continue;
      const Term& term = k.fit.*kTermMember[t];
      const double c = coefficientFromTerm(t, term.value);
      if (!std::isfinite(term.hi)) {
        unbounded = unbounded || k.mask == chosen.best;
        continue;
      }
      // Under a misfit the candidates are fitted under the covariance with the model-error
      // floor, which is the misfit's widening: scaling by interval_scale as well widened twice.
      const double sd = (coefficientFromTerm(t, term.hi) - c) / z_ref;
      if (!(sd > 0.0)) continue;
      const unsigned without = k.mask & ~(1u << j);
      const bool selected_by_z = !(s.required & (1u << j)) && without != 0;
      const double a = selected_by_z ? std::sqrt(s.costOf(k.mask) - s.costOf(without)) : -kInfinity;
      evidence.push_back({k.score, c, sd, a});  // the score, made a weight below
    }
    // Weights relative to the best candidate that holds the term (MATA renormalises over them).
    double lowest = kInfinity;
    for (const SelectedEstimate& e : evidence) lowest = std::min(lowest, e.weight);
    for (SelectedEstimate& e : evidence) e.weight = std::exp(-0.5 * (e.weight - lowest));
    if (unbounded) {
      slots[t]->hi = kInfinity;
      continue;
    }
    if (evidence.empty()) continue;
    const Interval limits = selectiveAveragedInterval(evidence, s.base.confidence);
    slots[t]->lo = termFromCoefficient(t, std::min(limits.lo, coefficientFromTerm(t, slots[t]->value)));
    slots[t]->hi = termFromCoefficient(t, std::max(limits.hi, coefficientFromTerm(t, slots[t]->value)));
  }
  // B and K substitute for each other over the long-τ end of a record (a floor against a rise):
  // where the selection kept one and left the other out, the one kept carries the other's share
  // (tactical FOG: resolved B held the truth in 15 of 37 records with K left out, 41 %, its
  // estimate 1.16× what the fit with both gives; MEMS B in 27 of 59). Conditioning on the
  // selection cannot mend that: it covers the chosen model's own coefficient, not the truth, when
  // that model lacks a term the data did not rule out. So the interval of the one kept is its
  // interval in the model with both, under that model's own Σ (extended to the chosen model's
  // value if that lies outside); if the other comes out 0 there, the chosen model is that model.
  if (!chosen.misfit && s.bit_k < s.allowed.size()) {
    // And a ramp kept with K left out is taken in the model with K, as its claim was tested (a
    // ramp swamps the RRW's rise: in MEMS + ramp records K was left out in 90 of 100 and R came
    // out 1.05× its truth, its interval holding it in 27 %). Not K with R: a K kept with R free
    // is widened by R's τ² in every record whose R comes out > 0 (K covered 84–87 % so).
    for (const auto& [kept, other] :
         {std::pair{s.bit_b, s.bit_k}, std::pair{s.bit_k, s.bit_b}, std::pair{s.bit_r, s.bit_k}}) {
      if (kept >= s.allowed.size() || other >= s.allowed.size() || !(chosen.best & (1u << kept)) ||
          (chosen.best & (1u << other)) || (chosen.excluded & (1u << other)) ||
          !s.fitsPoints(chosen.best | (1u << other)) || done.conditioned[static_cast<std::size_t>(s.allowed[kept])])
        continue;
      const FitOptions both = s.optionsFor(chosen.best | (1u << other));
      NoiseFit f = fitWith(s.range, both, weightingOf(chosen.final_chol));
      if (!((f.*kTermMember[s.allowed[other]]).value > 0.0)) continue;
      const Eigen::MatrixXd l = s.factorOf(f);
      f = fitWith(s.range, both, weightingOf(l));
      const Term& in_both = f.*kTermMember[s.allowed[kept]];
      if (!((f.*kTermMember[s.allowed[other]]).value > 0.0) || !std::isfinite(in_both.hi)) continue;
      Term& mine_t = *slots[s.allowed[kept]];
      mine_t.lo = std::min(in_both.lo, mine_t.value);
      mine_t.hi = std::max(in_both.hi, mine_t.value);
    }
  }
  // τ_m keeps its interval in the chosen model, which includes the coefficients' uncertainty (its
  // column is in the normal matrix), where conditionalIntervals did not replace it.
}

}  // namespace nf::est::allan::detail
