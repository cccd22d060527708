#include "nf/bench/campaign_design.h"

#include <algorithm>
#include <cmath>
#include <future>
#include <limits>
#include <stdexcept>

#include "nf/core/units.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/error_budget.h"

namespace nf::bench {
namespace {

/// IEEE 952's flicker floor σ = 0.664 B against a first-order Gauss–Markov AVAR peak of 0.6185 σ_GM
/// at τ = 1.89 τ_m: the Gauss–Markov process with the same peak at the curve's minimum stands in for
/// bias instability (the filters model Gauss–Markov, not flicker).
constexpr double kFlickerToMarkovSigma = 0.664 / 0.6185;
constexpr double kMarkovPeakTauRatio = 1.89;

bool rotatesContinuously(est::Algorithm a) {
  return a == est::Algorithm::kContinuous || a == est::Algorithm::kContinuousExt;
}

/// The largest line of the closed-form budget for the algorithm's schedule.
std::string limitingSource(const est::Parameters& p, est::Algorithm a, double fine_s, double rate) {
  const est::ErrorBudget b = est::azimuthErrorBudget(p.imu, p.site, fine_s, rate);
  const std::pair<const char*, const est::BudgetLine*> lines[] = {
      {"bias", &b.bias}, {"arw", &b.arw}, {"rrw", &b.rrw}, {"markov", &b.markov}};
  const char* best = "arw";
  double best_v = -1.0;
  for (const auto& [name, line] : lines) {
    const double v = a == est::Algorithm::kFixed         ? line->static_sigma
                     : a == est::Algorithm::kTwoPosition ? line->two_position_sigma
                                                         : line->rotating_sigma;
    if (v > best_v) {
      best_v = v;
      best = name;
    }
  }
  return best;
}

/// One covariance run, reported at every duration of the grid (a run to T reports at t ≤ T exactly
/// as a run of length t would: the filters are causal and the schedule does not depend on T, except
/// the two-position flip, which is at T/2 and so needs a run per duration).
std::vector<DesignCell> analyse(const est::Parameters& base, est::Algorithm a, double rate_deg_s, double coarse_s,
                                const std::vector<double>& fines, const std::atomic<bool>* cancel) {
  std::vector<DesignCell> out;
  // The coarse alignment before fine alignment is at rest, or turning at this rate when the bench
  // would turn it (three turns or more in the window).
  const HeadingPrior prior = fineHeadingPrior(base, a, coarse_s, rate_deg_s * units::kRadPerDeg);
  auto run = [&](double length, const std::vector<double>& times) {
    est::Parameters p = base;
    p.tuning.init_heading_sigma = prior.sigma;
    p.schedule.duration = length;
    p.schedule.rotation_rate = rate_deg_s * units::kRadPerDeg;
    if (a == est::Algorithm::kTwoPosition) p.schedule.flip_time = 0.5 * length;
    est::CovarianceOptions o;
    o.report_times = times;
    const double rate = rotatesContinuously(a) ? rate_deg_s * units::kRadPerDeg : 0.0;
    for (const est::CovariancePoint& pt : est::analyzeCovariance(est::filterVariantOf(a), p, o)) {
      const NorthVerdict verdict = northVerdict(pt.true_heading_sigma, prior, pt.time);
      out.push_back({a, rate_deg_s, pt.time, units::radToDeg(pt.true_heading_sigma),
                     limitingSource(base, a, pt.time, rate), prior, verdict.findable, verdict.reason});
    }
  };
  if (a == est::Algorithm::kTwoPosition) {
    for (double t : fines) {
      if (cancel && cancel->load()) break;
      run(t, {t});
    }
  } else {
    run(fines.back(), fines);
  }
  return out;
}

}  // namespace

CampaignDesign designCampaign(const est::Parameters& model, double target_deg, const DesignGridOptions& options) {
  if (options.rates_deg_s.empty()) throw std::invalid_argument("design: at least one rotation rate");
  if (!(options.step_s > 0.0) || !(options.max_fine_s >= options.step_s))
    throw std::invalid_argument("design: the duration step must be > 0 and at most the longest duration");
  if (!(target_deg > 0.0)) throw std::invalid_argument("design: the target sigma must be > 0");
  if (options.threads < 1) throw std::invalid_argument("design: at least one worker thread");
  if (!(options.coarse_s > 0.0)) throw std::invalid_argument("design: the coarse duration must be > 0");

  std::vector<double> fines;
  for (double t = options.step_s; t <= options.max_fine_s + 1e-9; t += options.step_s) fines.push_back(t);
  // The two-position turn must fit: drop durations too short for flip + turn.
  const double min_fine = 2.0 * model.schedule.flip_duration + model.schedule.filter_dt;

  // Independent analyses on the worker threads, in a fixed order so the output is deterministic.
  struct Job {
    est::Algorithm a;
    double rate;
  };
  std::vector<Job> jobs;
  for (est::Algorithm a : est::kAllAlgorithms) {
    if (rotatesContinuously(a)) {
      for (double r : options.rates_deg_s) jobs.push_back({a, r});
    } else {
      jobs.push_back({a, 0.0});
    }
  }
  std::vector<std::vector<DesignCell>> results(jobs.size());
  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  const int total = static_cast<int>(jobs.size());
  auto worker = [&] {
    for (std::size_t j; (j = next.fetch_add(1)) < jobs.size();) {
      if (options.cancel && options.cancel->load()) return;
      std::vector<double> f = fines;
      if (jobs[j].a == est::Algorithm::kTwoPosition)
        f.erase(std::remove_if(f.begin(), f.end(), [&](double t) { return t < min_fine; }), f.end());
      if (!f.empty()) results[j] = analyse(model, jobs[j].a, jobs[j].rate, options.coarse_s, f, options.cancel);
      const int d = ++done;
      if (options.progress) options.progress(d, total);
    }
  };
  std::vector<std::future<void>> pool;
  for (int t = 1; t < options.threads; ++t) pool.push_back(std::async(std::launch::async, worker));
  // A worker's exception reaches the caller only after every worker stopped (the futures hold
  // references to this frame).
  std::exception_ptr failure;
  try {
    worker();
  } catch (...) {
    failure = std::current_exception();
  }
  for (auto& f : pool) {
    try {
      f.get();
    } catch (...) {
      if (!failure) failure = std::current_exception();
    }
  }
  if (failure) std::rethrow_exception(failure);

  CampaignDesign design;
  design.cancelled = options.cancel && options.cancel->load();
  for (const auto& cells : results) design.grid.insert(design.grid.end(), cells.begin(), cells.end());
  for (est::Algorithm a : est::kAllAlgorithms) {
    DesignRecommendation r;
    r.algorithm = a;
    r.best.algorithm = a;
    r.best.sigma_deg = std::numeric_limits<double>::infinity();
    // An algorithm without cells (a cancelled design) has no verdict either way.
    const bool has_cells =
        std::any_of(design.grid.begin(), design.grid.end(), [a](const DesignCell& c) { return c.algorithm == a; });
    r.north_findable = !has_cells || std::any_of(design.grid.begin(), design.grid.end(), [a](const DesignCell& c) {
      return c.algorithm == a && c.north_findable;
    });
    for (const DesignCell& c : design.grid) {
      if (c.algorithm != a) continue;
      // A cell that finds no north is never a recommendation, and the best of a grid that has
      // findable cells is one of them.
      if ((c.north_findable || !r.north_findable) && c.sigma_deg < r.best.sigma_deg) r.best = c;
      if (c.north_findable && c.sigma_deg <= target_deg &&
          (!r.meets || c.fine_s < r.meets->fine_s || (c.fine_s == r.meets->fine_s && c.sigma_deg < r.meets->sigma_deg)))
        r.meets = c;
    }
    if (!r.north_findable && std::isfinite(r.best.sigma_deg)) {
      r.reason = northVerdict(r.best.sigma_deg * units::kRadPerDeg, r.best.prior, options.max_fine_s).reason;
    }
    design.recommendations.push_back(r);
  }
  return design;
}

est::GyroErrorModel gyroModelFromMeasuredTerms(const MeasuredGyroTerms& terms, const est::GyroErrorModel& base) {
  est::GyroErrorModel g = base;
  g.arw = terms.arw_deg_rt_h * units::kDegPerRootHour;
  g.rrw = terms.rrw_deg_h_rt_h * units::kDegPerHourPerRootHour;
  if (!(g.arw > 0.0)) throw std::invalid_argument("arw: the model needs a resolved ARW");
  g.markov_sigma = 0.0;
  if (terms.markov_sigma_deg_h > 0.0) {
    if (!(terms.markov_tau_s > 0.0)) throw std::invalid_argument("markov_tau: needed with markov_sigma");
    g.markov_sigma = terms.markov_sigma_deg_h * units::kDegPerHour;
    g.markov_tau = terms.markov_tau_s;
  } else if (terms.bias_instability_deg_h > 0.0) {
    if (!(terms.curve_minimum_tau_s > 0.0))
      throw std::invalid_argument("tau_min_s: needed to place the bias instability");
    g.markov_sigma = kFlickerToMarkovSigma * terms.bias_instability_deg_h * units::kDegPerHour;
    g.markov_tau = terms.curve_minimum_tau_s / kMarkovPeakTauRatio;
  }
  return g;
}

}  // namespace nf::bench
