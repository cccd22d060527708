#pragma once
// Private to the trial procedure: the estimation half of a trial (coarse, then fine alignment over
// samples that carry table angles), shared by the live trial, which drives the devices in
// trial_procedure.cpp, and by reprocessing a stored record. Kept apart so that each file holds one
// of the two jobs.
#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "nf/bench/heading_prior.h"
#include "nf/bench/trial_procedure.h"
#include "nf/estimation/alignment_filter.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/east_gyro.h"

namespace nf::bench::trial_detail {

// Seconds of fine alignment skipped before the compensated east gyro is recorded: the filter's
// drift estimate has not converged before (docs/theory.md §11).
constexpr double kEastGyroSkipS = 60.0;

/// The filter's parameters with the trial's schedule (duration, rate, flip) written in, and the
/// heading prior of its coarse alignment with the rate random walk `coarse_rrw_age_s` old at the
/// coarse start (0: the walk starts with coarse alignment, as the ideal prediction assumes).
/// `prior`, when given, receives that heading prior.
est::Parameters filterParameters(const TrialSettings& s, double coarse_rrw_age_s = 0.0, HeadingPrior* prior = nullptr);
bool rotates(est::Algorithm a);
/// Whether a rotating trial's coarse alignment runs while rotating (enough turns) or at rest.
bool coarseWhileRotating(const TrialSettings& s);

/// Coarse then fine alignment over a stream of samples that carry table angles; shared by the
/// live trial and by reprocessing.
class AlignmentPipeline {
 public:
  explicit AlignmentPipeline(const TrialSettings& s)
      : settings_(s), params_(filterParameters(s)), coarse_(s.params.site, s.coarse_s), east_(kEastGyroSkipS) {}

  void add(const est::ImuSample& sample);

  bool inFine() const { return filter_ != nullptr; }
  double tableHeading() const { return filter_ ? filter_->tableHeading() : 0.0; }
  double headingSigma() const { return filter_ ? filter_->headingSigma() : 0.0; }
  double fineElapsed() const { return filter_ ? filter_->time() - fine_start_t_ : 0.0; }
  bool fineDone() const { return filter_ && fineElapsed() >= settings_.fine_s - 1e-9; }
  double coarseElapsed() const { return coarse_.elapsed(); }
  /// The fine filter's heading prior (valid once inFine()).
  const HeadingPrior& prior() const { return prior_; }

  void finish(TrialResult& r) const;

 private:
  const TrialSettings& settings_;
  est::Parameters params_;
  est::InertialCoarseAlignment coarse_;
  bool coarse_started_ = false;
  std::uint64_t coarse_start_seq_ = 0;
  Eigen::Matrix3d c_coarse_ = Eigen::Matrix3d::Identity();
  std::unique_ptr<est::AlignmentFilter> filter_;
  HeadingPrior prior_;
  double fine_start_t_ = 0.0;
  std::uint64_t fine_start_seq_ = 0;
  double fine_start_angle_ = 0.0;
  double previous_angle_ = 0.0;
  double next_series_t_ = 1.0;
  std::vector<SeriesPoint> series_;
  std::vector<double> motion_t_;
  std::vector<double> motion_angle_;
  est::CompensatedEastGyro east_;
  std::vector<est::ImuSample> static_fine_;
};
}  // namespace nf::bench::trial_detail
