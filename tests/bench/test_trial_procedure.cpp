// The trial procedure's phases, gates and failures over the simulated world (direct seam), and the
// estimates it produces against the world's truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "direct_sim_devices.h"
#include "nf/bench/heading_prior.h"
#include "nf/bench/trial_procedure.h"
#include "nf/core/units.h"
#include "nf/estimation/coarse_alignment.h"
#include "nf/estimation/covariance_analysis.h"
#include "nf/estimation/rotation.h"

namespace nf::bench {
namespace {

constexpr double kDeg = 0.017453292519943295;
using testing::DirectSimImu;
using testing::DirectSimTurntable;

hal::sim::SimWorldConfig world(std::uint64_t seed, bool errors = true) {
  hal::sim::SimWorldConfig c = hal::sim::SimWorldConfig::reference(seed);
  if (!errors) c.errors = est::ImuErrorModel{};
  c.table_heading = 30.0 * kDeg;
  return c;
}

TrialSettings settings(est::Algorithm a, double azimuth_deg) {
  TrialSettings s;
  s.algorithm = a;
  s.azimuth = azimuth_deg * kDeg;
  s.settle_s = 2.0;
  s.coarse_s = 36.0;  // one turn at 10 deg/s
  s.fine_s = 60.0;
  s.flip_time_s = 30.0;
  s.reference_table_heading = 30.0 * kDeg;
  return s;
}

TEST(TrialProcedure, FixedTrialOnErrorFreeDataFindsTheTableHeading) {
  hal::sim::SimWorld w(world(1, false));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialSettings s = settings(est::Algorithm::kFixed, 60.0);
  s.params.imu = est::ImuErrorModel{};  // the gate's ARW is zero too
  const TrialResult r = runTrial(s, table, imu);
  ASSERT_EQ(r.status, RunStatus::kFinished) << r.reason;
  ASSERT_TRUE(r.heading_error.has_value());
  EXPECT_LT(std::abs(*r.heading_error), 0.01 * kDeg);
  EXPECT_NEAR(r.final_heading, 90.0 * kDeg, 0.01 * kDeg);
  EXPECT_EQ(r.series.size(), 60u);
  EXPECT_FALSE(table.heartbeat);  // switched off again
  // Every sample kept, in order, with the table's true angle put on it through the latch.
  ASSERT_FALSE(r.raw.empty());
  for (std::size_t i = 1; i < r.raw.size(); ++i) ASSERT_EQ(r.raw[i].seq, r.raw[i - 1].seq + 1);
  EXPECT_NEAR(est::wrapTwoPi(r.raw.back().table_angle), 60.0 * kDeg, 1e-6);
}

TEST(TrialProcedure, TableAnglesFromTheLatchMatchTheTruthWhileRotating) {
  hal::sim::SimWorld w(world(2));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  std::vector<double> truth;
  imu.on_sample = [&](std::uint64_t) { truth.push_back(w.tableState().alpha); };
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu);
  ASSERT_EQ(r.status, RunStatus::kFinished) << r.reason;
  ASSERT_LE(r.raw.size(), truth.size());
  // One turn of coarse alignment is too short to gain from rotation, so the table spins up when
  // fine alignment starts (0.5 s at 20 deg/s^2). At constant rate the latch interpolation is exact
  // to the encoder resolution (2π/2^24); during the spin-up, latches 0.1 s apart bound the
  // interpolation error by a T²/8 = 20 deg/s^2 (0.1 s)^2 / 8 = 4.363e-4 rad, plus one encoder
  // count (3.7e-7 rad).
  double worst_at_rate = 0.0;
  double worst_spin_up = 0.0;
  for (const est::ImuSample& s : r.raw) {
    if (s.seq < r.fine_start_seq) continue;
    const double e = std::abs(s.table_angle - truth.at(s.seq));
    (s.seq > r.fine_start_seq + 300 ? worst_at_rate : worst_spin_up) =
        std::max(s.seq > r.fine_start_seq + 300 ? worst_at_rate : worst_spin_up, e);
  }
  EXPECT_LT(worst_at_rate, 2 * 6.283185307179586 / (1 << 24));
  EXPECT_LT(worst_spin_up, 4.367e-4);
  EXPECT_GT(worst_spin_up, 1e-5);  // the spin-up does happen inside fine alignment
}

TEST(TrialProcedure, ContinuousExtErrorIsWithinFiveSigmaOfItsPrediction) {
  hal::sim::SimWorld w(world(3));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  const TrialSettings s = settings(est::Algorithm::kContinuousExt, 120.0);
  const TrialResult r = runTrial(s, table, imu);
  ASSERT_EQ(r.status, RunStatus::kFinished) << r.reason;
  const double predicted = predictedHeadingSigma(s);
  EXPECT_GT(predicted, 0.0);
  EXPECT_LT(std::abs(*r.heading_error), 5.0 * predicted);
  EXPECT_GT(r.heading_sigma, 0.0);
  EXPECT_FALSE(r.east_rate_compensated.empty());
  EXPECT_GE(table.stops, 1);  // rotation stopped at the end
}

TEST(TrialProcedure, TwoPositionFlipsHalfATurnAtTheFlipTime) {
  hal::sim::SimWorld w(world(4));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  const TrialResult r = runTrial(settings(est::Algorithm::kTwoPosition, 60.0), table, imu);
  ASSERT_EQ(r.status, RunStatus::kFinished) << r.reason;
  EXPECT_NEAR(est::wrapTwoPi(r.raw.back().table_angle), 240.0 * kDeg, 1e-5);
  const std::uint64_t flip_seq = r.fine_start_seq + 3000;  // 30 s at 100 Hz
  EXPECT_NEAR(est::wrapTwoPi(r.raw.at(flip_seq - r.raw.front().seq - 10).table_angle), 60.0 * kDeg, 1e-5);
  EXPECT_TRUE(r.heading_error.has_value());
}

TEST(TrialProcedure, AFlipSlowerThanFlipDurationFailsTheTrial) {
  // The simulated table turns 180 deg in about 6 s; 2 s is not enough, 18 s is.
  for (const double allowed_s : {2.0, 18.0}) {
    hal::sim::SimWorld w(world(4));
    DirectSimTurntable table(w);
    DirectSimImu imu(w);
    TrialSettings s = settings(est::Algorithm::kTwoPosition, 60.0);
    s.flip_duration_s = allowed_s;
    const TrialResult r = runTrial(s, table, imu);
    if (allowed_s < 6.0) {
      EXPECT_EQ(r.status, RunStatus::kFailed);
      EXPECT_EQ(r.failure, FailureKind::kTurntable);
      EXPECT_NE(r.reason.find("flip did not end within 2.0 s"), std::string::npos) << r.reason;
      EXPECT_NE(r.reason.find("two_position.flip_duration_s"), std::string::npos) << r.reason;
    } else {
      EXPECT_EQ(r.status, RunStatus::kFinished) << r.reason;
    }
  }
}

TEST(TrialProcedure, LostSamplesBeyondTheGateFailTheTrialWithTheCount) {
  for (const std::uint64_t limit : {2u, 3u}) {
    hal::sim::SimWorld w(world(5));
    DirectSimTurntable table(w);
    DirectSimImu imu(w);
    imu.lost_seqs = {4000, 4500, 5000};  // during coarse and fine alignment
    TrialSettings s = settings(est::Algorithm::kFixed, 0.0);
    s.max_missing_samples = limit;
    const TrialResult r = runTrial(s, table, imu);
    const auto gate =
        std::find_if(r.gates.begin(), r.gates.end(), [](const GateResult& g) { return g.name == "missing-samples"; });
    ASSERT_NE(gate, r.gates.end());
    EXPECT_EQ(gate->value, 3.0);
    EXPECT_EQ(gate->limit, static_cast<double>(limit));
    if (limit < 3) {
      EXPECT_EQ(r.status, RunStatus::kFailed);
      EXPECT_EQ(r.failure, FailureKind::kGate);
      EXPECT_NE(r.reason.find("3 samples lost"), std::string::npos) << r.reason;
      EXPECT_NE(r.reason.find("gates.max_missing_samples"), std::string::npos) << r.reason;
    } else {
      EXPECT_EQ(r.status, RunStatus::kFinished) << r.reason;
      EXPECT_TRUE(gate->passed);
    }
  }
}

TEST(TrialProcedure, TheTrialRecordsItsDrivenMotionAndTheRandomWalksAge) {
  hal::sim::SimWorld w(world(7));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialSettings s = settings(est::Algorithm::kTwoPosition, 90.0);
  s.imu_warmup_s = 100.0;
  const TrialResult r = runTrial(s, table, imu);
  ASSERT_EQ(r.status, RunStatus::kFinished) << r.reason;
  // The world's clock starts at power-on; fine alignment starts after the move, settle and coarse.
  const double fine_start_t = r.raw.at(r.fine_start_seq - r.raw.front().seq).t - 0.01;
  EXPECT_NEAR(r.fine_start_rrw_age_s, 100.0 + fine_start_t, 1e-9);
  EXPECT_GT(fine_start_t, s.settle_s + s.coarse_s);
  // At rest before the flip, half a turn after it, in between while it turns.
  EXPECT_NEAR(r.fine_motion.angle(29.0), 0.0, 1e-5);
  EXPECT_NEAR(r.fine_motion.angle(59.0), units::kPi, 1e-5);
  EXPECT_GT(r.fine_motion.angle(33.0), 0.1);
  EXPECT_LT(r.fine_motion.angle(33.0), units::kPi - 0.1);
  // The prediction for this trial differs from the ideal schedule's (a 6 s flip instead of 18 s,
  // and the walk's age) and is what covariance analysis gives for the recorded motion.
  const double ideal = predictedHeadingSigma(s);
  const double own = predictedHeadingSigma(s, r);
  EXPECT_GT(std::abs(own - ideal), 1e-4 * ideal);
  // The fine filter started from its own coarse alignment's prediction (walk as old as at the
  // coarse start), not from the parameters' 1°; the prediction uses the same prior.
  const bench::HeadingPrior prior =
      bench::fineHeadingPrior(s.params, s.algorithm, s.coarse_s, s.rotation_rate, r.fine_start_rrw_age_s - s.coarse_s);
  EXPECT_EQ(r.fine_heading_prior, prior.sigma);
  EXPECT_NE(r.fine_heading_prior, s.params.tuning.init_heading_sigma);
  est::CoarseSchedule coarse;
  coarse.duration = s.coarse_s;
  coarse.gyro_rrw_age = r.fine_start_rrw_age_s - s.coarse_s;
  EXPECT_EQ(r.fine_heading_prior, est::coarseHeadingBudget(s.params.imu, s.params.site, coarse).total);
  est::Parameters p = s.params;
  p.tuning.init_heading_sigma = r.fine_heading_prior;
  p.schedule.duration = s.fine_s;
  p.schedule.flip_time = s.flip_time_s;
  p.schedule.gyro_rrw_age = r.fine_start_rrw_age_s;
  est::CovarianceOptions o;
  o.report_times = {s.fine_s};
  o.motion = r.fine_motion;
  EXPECT_DOUBLE_EQ(own, est::analyzeCovariance(est::FilterVariant::kTwoPosition, p, o).back().true_heading_sigma);
}

TEST(TrialProcedure, TiltGateFailsAndSaysWhy) {
  hal::sim::SimWorldConfig c = world(5);
  c.table_pitch = 2.0 * kDeg;
  hal::sim::SimWorld w(c);
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  const TrialResult r = runTrial(settings(est::Algorithm::kFixed, 0.0), table, imu);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.failure, FailureKind::kGate);
  EXPECT_NE(r.reason.find("tilt 2.0"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("limit 1.000 deg"), std::string::npos) << r.reason;
}

TEST(TrialProcedure, NoiseGateFailsWhenTheGyroIsNoisierThanItsModel) {
  hal::sim::SimWorldConfig c = world(6);
  c.errors.gyro.arw *= 3.0;
  hal::sim::SimWorld w(c);
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  const TrialResult r = runTrial(settings(est::Algorithm::kFixed, 0.0), table, imu);
  EXPECT_EQ(r.failure, FailureKind::kGate);
  EXPECT_NE(r.reason.find("gyro-noise"), std::string::npos) << r.reason;
}

TEST(TrialProcedure, AbortStopsTheTableAndMarksTheTrialAborted) {
  hal::sim::SimWorld w(world(7));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  std::atomic<bool> abort{false};
  imu.on_sample = [&](std::uint64_t n) {
    if (n == 3000) abort = true;
  };
  TrialControl control;
  control.abort = &abort;
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu, control);
  EXPECT_EQ(r.status, RunStatus::kAborted);
  EXPECT_GE(table.stops, 1);
  EXPECT_FALSE(table.heartbeat);
}

TEST(TrialProcedure, EmergencyStopMidTrialFailsWithItsOwnKind) {
  hal::sim::SimWorld w(world(8));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  imu.on_sample = [&](std::uint64_t n) {
    if (n == 4000) w.withTable([](hal::sim::TableModel& t) { t.emergencyStop(); });
  };
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu);
  EXPECT_EQ(r.failure, FailureKind::kEmergencyStop) << r.reason;
}

TEST(TrialProcedure, SilentImuFailsTheTrialWithTheLastSampleTime) {
  hal::sim::SimWorld w(world(9));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  imu.silent_after = 2500;
  const TrialResult r = runTrial(settings(est::Algorithm::kFixed, 0.0), table, imu);
  EXPECT_EQ(r.failure, FailureKind::kImuSilent);
  EXPECT_NE(r.reason.find("t = 25.00 s"), std::string::npos) << r.reason;
}

TEST(TrialProcedure, ReprocessingWithTheSameAlgorithmReproducesTheLiveResultExactly) {
  hal::sim::SimWorld w(world(10));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  const TrialSettings s = settings(est::Algorithm::kContinuous, 300.0);
  const TrialResult live = runTrial(s, table, imu);
  ASSERT_EQ(live.status, RunStatus::kFinished) << live.reason;
  const TrialResult again = reprocessTrial(s, live.raw, live.coarse_start_seq);
  ASSERT_EQ(again.status, RunStatus::kFinished) << again.reason;
  EXPECT_EQ(again.table_heading, live.table_heading);
  EXPECT_EQ(again.heading_sigma, live.heading_sigma);
  TrialSettings ext = s;
  ext.algorithm = est::Algorithm::kContinuousExt;
  const TrialResult other = reprocessTrial(ext, live.raw, live.coarse_start_seq);
  ASSERT_EQ(other.status, RunStatus::kFinished) << other.reason;
  EXPECT_NE(other.table_heading, live.table_heading);
}

TEST(TrialProcedure, ReprocessRefusesARotatingAlgorithmOnARecordTakenAtRest) {
  hal::sim::SimWorld w(world(11));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialSettings s = settings(est::Algorithm::kFixed, 0.0);
  const TrialResult live = runTrial(s, table, imu);
  ASSERT_EQ(live.status, RunStatus::kFinished) << live.reason;
  s.algorithm = est::Algorithm::kContinuousExt;
  const TrialResult r = reprocessTrial(s, live.raw, live.coarse_start_seq);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_NE(r.reason.find("at rest"), std::string::npos);
}

// After a trial, let simulated time run on: a table that was sent stop comes to rest; one that
// was not keeps turning at the trial's rate.
double rateAfter(hal::sim::SimWorld& w, double seconds) {
  const auto n = static_cast<int>(seconds * w.config().sample_rate);
  for (int i = 0; i < n; ++i) w.nextSample();
  return w.tableState().rate;
}

// A turntable whose link breaks: every command and poll after the first `working` polls throws,
// as the Modbus driver does when the TCP connection is gone.
class BreakingTurntable : public DirectSimTurntable {
 public:
  BreakingTurntable(hal::sim::SimWorld& w, int working) : DirectSimTurntable(w), working_(working) {}
  hal::TurntableStatus status() override {
    if (polls >= working_) broken = true;
    if (broken) throw hal::HalError(hal::HalErrorKind::kConnection, "modbus: read holding registers: Broken pipe");
    return DirectSimTurntable::status();
  }
  void stop() override {
    if (broken) throw hal::HalError(hal::HalErrorKind::kConnection, "modbus: write register: Broken pipe");
    DirectSimTurntable::stop();
  }
  bool broken = false;

 private:
  int working_;
};

TEST(TrialProcedure, AnImuThatThrowsFailsAsAnImuFailureAndTheTableIsStopped) {
  hal::sim::SimWorld w(world(11));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  imu.on_sample = [&](std::uint64_t n) {
    // Well into fine alignment, with the table turning.
    if (n == 5000) throw hal::HalError(hal::HalErrorKind::kSystem, "can0: recvmsg: Network is down");
  };
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.failure, FailureKind::kImu) << r.reason;
  EXPECT_NE(r.reason.find("recvmsg: Network is down"), std::string::npos) << r.reason;
  EXPECT_EQ(r.teardown_failures, 0);
  EXPECT_FALSE(table.heartbeat);
  EXPECT_NE(w.tableState().rate, 0.0);  // it was turning when the IMU failed
  EXPECT_EQ(rateAfter(w, 5.0), 0.0);
}

TEST(TrialProcedure, AFilterThatThrowsIsAnInternalFailureAndTheTableIsStopped) {
  hal::sim::SimWorld w(world(12));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialSettings s = settings(est::Algorithm::kContinuous, 0.0);
  // A NaN measurement σ makes the first zero-velocity update's innovation covariance not
  // positive definite; the checked update throws std::runtime_error after the spin-up command.
  s.params.tuning.velocity_meas_sigma = std::nan("");
  const TrialResult r = runTrial(s, table, imu);
  EXPECT_EQ(r.status, RunStatus::kFailed);
  EXPECT_EQ(r.failure, FailureKind::kInternal) << r.reason;
  EXPECT_EQ(r.reason.rfind("internal error: ", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("not positive definite"), std::string::npos) << r.reason;
  EXPECT_GE(table.stops, 1);
  EXPECT_FALSE(table.heartbeat);
  EXPECT_EQ(rateAfter(w, 5.0), 0.0);
}

TEST(TrialProcedure, AnyOtherExceptionIsAnInternalFailureWithItsMessage) {
  hal::sim::SimWorld w(world(13));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialControl control;
  control.live = [](const LiveSample& l) {
    if (std::string(l.phase) == "fine") throw std::logic_error("live plot: series full");
  };
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu, control);
  EXPECT_EQ(r.failure, FailureKind::kInternal) << r.reason;
  EXPECT_EQ(r.reason, "internal error: live plot: series full");
  EXPECT_FALSE(table.heartbeat);
  EXPECT_EQ(rateAfter(w, 5.0), 0.0);
}

TEST(TrialProcedure, ATurntableErrorIsATurntableFailureAndAFailedTeardownIsCounted) {
  hal::sim::SimWorld w(world(14));
  BreakingTurntable table(w, 20);
  DirectSimImu imu(w);
  std::vector<std::string> faults;
  TrialControl control;
  control.event = [&](const std::string& kind, const std::string& message) {
    if (kind == "fault") faults.push_back(message);
  };
  const TrialResult r = runTrial(settings(est::Algorithm::kContinuous, 0.0), table, imu, control);
  EXPECT_EQ(r.failure, FailureKind::kTurntable) << r.reason;
  EXPECT_NE(r.reason.find("read holding registers"), std::string::npos) << r.reason;
  // The stop could not be sent over the broken link; the heartbeat-off could (this table's
  // setHeartbeat does not break), so one failure.
  EXPECT_EQ(r.teardown_failures, 1);
  ASSERT_EQ(faults.size(), 1u);
  EXPECT_NE(faults[0].find("teardown: stop failed"), std::string::npos) << faults[0];
  EXPECT_FALSE(table.heartbeat);
}

TEST(TrialProcedure, RefusesBadSettings) {
  hal::sim::SimWorld w(world(12));
  DirectSimTurntable table(w);
  DirectSimImu imu(w);
  TrialSettings s = settings(est::Algorithm::kTwoPosition, 0.0);
  s.flip_time_s = 100.0;
  EXPECT_THROW(runTrial(s, table, imu), std::invalid_argument);
  s = settings(est::Algorithm::kFixed, 400.0);
  EXPECT_THROW(runTrial(s, table, imu), std::invalid_argument);
}

}  // namespace
}  // namespace nf::bench
