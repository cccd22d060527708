// What is computed from a campaign's stored trials after they ran, by the runner at the end of a
// campaign and by the report: the scoring against the mean of trials and the east-gyro Allan
// curves. Apart from campaign_runner.cpp, which drives the trials.
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_runner.h"
#include "nf/core/units.h"
#include "nf/estimation/allan.h"
#include "nf/estimation/rotation.h"

namespace nf::bench {

std::vector<ScoredTrial> scoreTrials(const std::vector<db::FinishedTrial>& trials) {
  std::vector<ScoredTrial> out;
  // Inverse-variance weighted circular mean of the table-zero estimates, weights from the
  // predicted true σ: the reported σ of an over-confident filter would over-weight it.
  double sx = 0.0;
  double sy = 0.0;
  bool need_mean = false;
  for (const db::FinishedTrial& t : trials) {
    if (t.result.reference_source != db::ReferenceSource::kMeanOfTrials) continue;
    need_mean = true;
    const double zero = (t.result.final_heading_deg - t.row.azimuth_deg) * units::kRadPerDeg;
    const double sigma = t.result.predicted_sigma_deg.value_or(t.result.heading_sigma_deg) * units::kRadPerDeg;
    const double w = sigma > 0.0 ? 1.0 / (sigma * sigma) : 1.0;
    sx += w * std::cos(zero);
    sy += w * std::sin(zero);
  }
  const double mean_zero = need_mean ? std::atan2(sy, sx) : 0.0;
  for (const db::FinishedTrial& t : trials) {
    ScoredTrial s{t, t.result.reference_heading_deg, t.result.heading_error_deg};
    if (t.result.reference_source == db::ReferenceSource::kMeanOfTrials) {
      s.reference_heading_deg = est::wrapTwoPi(mean_zero + t.row.azimuth_deg * units::kRadPerDeg) / units::kRadPerDeg;
      s.heading_error_deg =
          est::wrapPi((t.result.final_heading_deg - s.reference_heading_deg) * units::kRadPerDeg) / units::kRadPerDeg;
    }
    out.push_back(s);
  }
  return out;
}

int storeEastGyroAllan(const CampaignPlan& plan, const est::Parameters& params, db::Store& store,
                       db::RowId campaign_id) {
  for (const db::AllanCurveRecord& c : store.allanCurves(campaign_id)) {
    if (c.dataset.rfind("east-gyro", 0) == 0) return 0;
  }
  const std::vector<db::FinishedTrial> trials = store.finishedTrials(campaign_id);
  auto first = [&](const char* algorithm) -> const db::FinishedTrial* {
    for (const db::FinishedTrial& t : trials) {
      // Several units: the first unit's (one curve pair per campaign; its parameters are the run's).
      if (t.row.unit == 0 && t.row.algorithm == algorithm && store.recordingInfo(t.row.id).samples > 0) return &t;
    }
    return nullptr;
  };
  int stored = 0;
  const double rate_hz = plan.devices.imu.sample_rate_hz;
  auto store_curve = [&](const std::vector<double>& east_rad_s, const db::FinishedTrial& t, const std::string& name) {
    if (east_rad_s.size() < 100) return;
    std::vector<double> east_deg_h(east_rad_s.size());
    for (std::size_t i = 0; i < east_rad_s.size(); ++i) east_deg_h[i] = east_rad_s[i] / units::kDegPerHour;
    const auto m = est::allan::octaveClusterSizes(static_cast<std::int64_t>(east_deg_h.size()));
    db::AllanCurveRecord curve;
    curve.dataset = name;
    curve.campaign_id = campaign_id;
    curve.trial_id = t.row.id;
    curve.unit = "deg/h";
    for (const est::allan::Point& p : est::allan::deviation(east_deg_h, rate_hz, m)) {
      curve.points.push_back({p.tau, p.deviation, p.lo, p.hi, p.terms});
    }
    store.storeAllanCurve(curve);
    ++stored;
  };
  auto reprocess = [&](const db::FinishedTrial& t) {
    const std::optional<est::Algorithm> a = est::algorithmFromName(t.row.algorithm);
    TrialSpec spec{t.row.index, 0, t.row.azimuth_deg, *a, t.row.repeat};
    return reprocessTrial(trialSettings(plan, params, spec), store.readRecording(t.row.id), coarseStartSeq(t.result));
  };
  if (const db::FinishedTrial* t = first("fixed")) {
    store_curve(reprocess(*t).east_rate_static, *t, "east-gyro before compensation");
  }
  if (const db::FinishedTrial* t = first("continuous-ext")) {
    store_curve(reprocess(*t).east_rate_compensated, *t, "east-gyro after compensation");
  }
  return stored;
}

}  // namespace nf::bench
