#include "alignment_pipeline.h"

#include <cmath>
#include <optional>

#include "nf/bench/heading_prior.h"
#include "nf/core/units.h"
#include "nf/estimation/rotation.h"

namespace nf::bench::trial_detail {

est::Parameters filterParameters(const TrialSettings& s, double coarse_rrw_age_s) {
  est::Parameters p = s.params;
  p.schedule.duration = s.fine_s;
  p.schedule.rotation_rate = s.rotation_rate;
  p.schedule.flip_time = s.flip_time_s;
  p.schedule.flip_duration = s.flip_duration_s;
  // The fine filter starts from what this trial's own coarse alignment can know (§8.1), never
  // from an assumed heading σ.
  p.tuning.init_heading_sigma =
      fineHeadingPrior(s.params, s.algorithm, s.coarse_s, s.rotation_rate, coarse_rrw_age_s).sigma;
  return p;
}

bool rotates(est::Algorithm a) {
  return a == est::Algorithm::kContinuous || a == est::Algorithm::kContinuousExt;
}

// The inertial-frame coarse alignment gains from rotation only over several turns: the
// horizontal accelerometer biases average out at whole turns, and with its 12 Wahba epochs a
// third of a turn apart one or two turns alias badly (seed-averaged RMS at 10 deg/s: 5.8 deg over
// 36 s, 0.88 over 72 s, 0.34 over 108 s, 0.22 over 144 s; at rest 0.71, 0.63, 0.64 deg over 36,
// 60, 144 s). Below three turns the rotating algorithms align coarsely at rest and spin up after
// (the rule is bench::coarseWhileRotating, which the prior's prediction uses too).
bool coarseWhileRotating(const TrialSettings& s) {
  return bench::coarseWhileRotating(rotates(s.algorithm), s.coarse_s, s.rotation_rate);
}

void AlignmentPipeline::add(const est::ImuSample& sample) {
  if (!filter_) {
    if (!coarse_started_) {
      coarse_started_ = true;
      coarse_start_seq_ = sample.seq;
    }
    coarse_.addSample(sample);
    if (coarse_.complete()) {
      c_coarse_ = coarse_.bodyToNav();
      // The filter's random-walk prior is the walk's real age: the IMU's time since power-on; its
      // heading prior is what this coarse alignment predicts with the walk as old as it was then.
      const double age = sample.t + settings_.imu_warmup_s;
      params_ = filterParameters(settings_, age - settings_.coarse_s);
      params_.schedule.gyro_rrw_age = age;
      filter_ =
          std::make_unique<est::AlignmentFilter>(settings_.algorithm, params_, c_coarse_, sample.t, sample.table_angle);
      fine_start_t_ = sample.t;
      fine_start_seq_ = sample.seq + 1;
      fine_start_angle_ = sample.table_angle;
      previous_angle_ = sample.table_angle;
      next_series_t_ = 1.0;
      motion_t_ = {0.0};
      motion_angle_ = {0.0};
    }
    return;
  }
  if (fineDone()) return;
  const Eigen::Matrix3d c_before = filter_->bodyToNav();
  filter_->addSample(sample);
  // Only forward in time: a sample stamped like the one before (a replayed or glitching stream)
  // would make the recorded motion ill-formed and adds nothing to it.
  if (sample.t - fine_start_t_ > motion_t_.back()) {
    motion_t_.push_back(sample.t - fine_start_t_);
    motion_angle_.push_back(sample.table_angle - fine_start_angle_);
  }
  if (settings_.record_east_gyro) {
    if (rotates(settings_.algorithm)) {
      east_.add(sample, previous_angle_, c_before, filter_->bodyToNav(), filter_->gyroDriftEstimate());
    } else if (settings_.algorithm == est::Algorithm::kFixed) {
      static_fine_.push_back(sample);
    }
  }
  previous_angle_ = sample.table_angle;
  const double elapsed = fineElapsed();
  if (elapsed >= next_series_t_ - 1e-9) {
    series_.push_back(
        {elapsed, filter_->tableHeading() * units::kDegPerRad, filter_->headingSigma() * units::kDegPerRad});
    next_series_t_ += 1.0;
  }
}

void AlignmentPipeline::finish(TrialResult& r) const {
  r.table_heading = filter_->tableHeading();
  r.final_heading = est::wrapTwoPi(r.table_heading + settings_.azimuth);
  r.heading_sigma = filter_->headingSigma();
  r.series = series_;
  r.coarse_start_seq = coarse_start_seq_;
  r.fine_start_seq = fine_start_seq_;
  r.coarse_c_b_n = c_coarse_;
  r.fine_start_table_angle = fine_start_angle_;
  r.fine_motion = est::TableMotion::sampled(motion_t_, motion_angle_);
  r.fine_start_rrw_age_s = params_.schedule.gyro_rrw_age;
  r.fine_heading_prior = params_.tuning.init_heading_sigma;
  if (settings_.record_east_gyro) {
    r.east_rate_compensated = east_.eastRate();
    if (!static_fine_.empty()) r.east_rate_static = est::uncompensatedEastRate(static_fine_, filter_->bodyToNav());
  }
  r.reference_table_heading = settings_.reference_table_heading;
  if (settings_.reference_table_heading) {
    const double ref = *settings_.reference_table_heading;
    r.heading_error = est::wrapPi(r.table_heading - ref);
    // First fine time after which the error stays within the threshold for good.
    std::optional<double> converged;
    for (const SeriesPoint& p : series_) {
      const double e = std::abs(est::wrapPi(p.table_heading_deg / units::kDegPerRad - ref));
      if (e > settings_.converge_threshold) {
        converged.reset();
      } else if (!converged) {
        converged = p.t_s;
      }
    }
    r.converge_time_s = converged;
  }
  r.status = RunStatus::kFinished;
  r.failure = FailureKind::kNone;
}

}  // namespace nf::bench::trial_detail
