#include "nf/bench/heading_prior.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "nf/core/units.h"
#include "nf/estimation/coarse_alignment.h"

namespace nf::bench {
namespace {

// Below three turns the coarse alignment's 12 Wahba epochs, a third of a turn apart or more,
// alias the rotating x/y errors badly (seed-averaged RMS at 10 deg/s: 5.8 deg over 36 s, 0.88 over
// 72 s, 0.34 over 108 s, 0.22 over 144 s), so the bench then aligns coarsely at rest.
constexpr double kMinCoarseTurns = 3.0;

}  // namespace

bool coarseWhileRotating(bool algorithm_rotates, double coarse_s, double rotation_rate) {
  return algorithm_rotates && coarse_s * std::abs(rotation_rate) >= kMinCoarseTurns * units::kTwoPi;
}

HeadingPrior fineHeadingPrior(const est::Parameters& params, bool algorithm_rotates, double coarse_s,
                              double rotation_rate, double rrw_age_s) {
  HeadingPrior prior;
  prior.coarse_s = coarse_s;
  prior.coarse_rotating = coarseWhileRotating(algorithm_rotates, coarse_s, rotation_rate);
  est::CoarseSchedule schedule;
  schedule.duration = coarse_s;
  schedule.rotation_rate = prior.coarse_rotating ? rotation_rate : 0.0;
  schedule.gyro_rrw_age = std::max(0.0, rrw_age_s);
  prior.coarse_sigma = est::coarseHeadingBudget(params.imu, params.site, schedule).total;
  const double cap = est::noHeadingInformationSigma();
  if (!params.tuning.heading_prior_from_coarse) {
    prior.from_coarse = false;
    prior.sigma = params.tuning.init_heading_sigma;
    prior.no_information = prior.sigma >= cap;
    return prior;
  }
  prior.no_information = prior.coarse_sigma >= cap;
  prior.sigma = std::min(prior.coarse_sigma, cap);
  return prior;
}

HeadingPrior fineHeadingPrior(const est::Parameters& params, est::Algorithm algorithm, double coarse_s,
                              double rotation_rate, double rrw_age_s) {
  const bool rotates = algorithm == est::Algorithm::kContinuous || algorithm == est::Algorithm::kContinuousExt;
  return fineHeadingPrior(params, rotates, coarse_s, rotation_rate, rrw_age_s);
}

NorthVerdict northVerdict(double sigma, const HeadingPrior& prior, double fine_s) {
  const double sigma_deg = units::radToDeg(sigma);
  const double prior_deg = units::radToDeg(prior.sigma);
  NorthVerdict v;
  if (prior.no_information) {
    v.findable = false;
    v.reason = fmt::format(
        "north cannot be found with this gyro in <= {:g} s: the {:g}-s coarse alignment leaves no heading information "
        "(predicted {:.3g} deg >= {:.1f} deg, a heading uniform on the circle), and the linearised fine filter cannot "
        "be trusted from there",
        fine_s, prior.coarse_s, units::radToDeg(prior.coarse_sigma), units::radToDeg(est::noHeadingInformationSigma()));
  } else if (sigma_deg > kMaxFoundHeadingSigmaDeg) {
    v.findable = false;
    v.reason =
        fmt::format("north cannot be found with this gyro in <= {:g} s: predicted {:.3g} deg is worse than {:g} deg",
                    fine_s, sigma_deg, kMaxFoundHeadingSigmaDeg);
  } else if (sigma >= kPriorGainRatio * prior.sigma) {
    v.findable = false;
    v.reason = fmt::format(
        "north cannot be found with this gyro in <= {:g} s by fine alignment: predicted {:.3g} deg is not {:g} % "
        "better than its prior {:.3g} deg ({}); the figure is the prior coming back, fine alignment adds nothing",
        fine_s, sigma_deg, 100.0 * (1.0 - kPriorGainRatio), prior_deg,
        prior.from_coarse ? fmt::format("the {:g}-s coarse alignment's", prior.coarse_s) : std::string("given"));
  }
  return v;
}

}  // namespace nf::bench
