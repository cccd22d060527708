// The campaign runner over a direct simulated session (the protocol stacks are exercised by the
// integration tests): persistence of every trial exactly once, resume, retries, suspend, e-stop
// pause, abort, and the mean-of-trials scoring.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <SQLiteCpp/SQLiteCpp.h>

#include "direct_sim_devices.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/lab_link.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "small_campaign.h"

namespace nf::bench {
namespace {

using units::kRadPerDeg;

CampaignPlan smallPlan() {
  return testing::smallPlan("runner test", {est::Algorithm::kFixed, est::Algorithm::kContinuousExt}, 2);
}

/// Fresh world per attempt (as the real simulated session), with scripted trouble.
class DirectSession : public DeviceSession {
 public:
  explicit DirectSession(const CampaignPlan& plan) : plan_(plan) {}
  void beginTrial(const TrialSpec& spec, int attempt) override {
    ++begun;
    hal::sim::SimWorldConfig c = hal::sim::SimWorldConfig::reference(1000 + spec.index * 10 + attempt);
    c.table_heading = plan_.bench.table_heading_deg * kRadPerDeg;
    if (spec.index == tilt_trial && attempt == 1) c.table_pitch = 5.0 * kRadPerDeg;
    world_ = std::make_unique<hal::sim::SimWorld>(c);
    table_ = std::make_unique<testing::DirectSimTurntable>(*world_);
    imu_ = std::make_unique<testing::DirectSimImu>(*world_);
    if (spec.index == silent_trial && attempt == 1) imu_->silent_after = 1500;
    hal::sim::SimWorld* w = world_.get();
    const int index = spec.index;
    const bool abort_here = abort_in_begun && begun == *abort_in_begun;
    const int throwing_imu_trial_now = attempt == 1 ? throwing_imu_trial : -1;
    imu_->on_sample = [this, w, index, abort_here, throwing_imu_trial_now](std::uint64_t n) {
      if (index == estop_trial && n == 2000) w->withTable([](hal::sim::TableModel& t) { t.emergencyStop(); });
      if (abort_here && n == 500) abort.store(true);
      if (index == throwing_imu_trial_now && n == 3000) throw hal::HalError(hal::HalErrorKind::kSystem, "recvmsg: EIO");
    };
  }
  void endTrial() override { ++ended; }
  bool recover(StopCause& why) override {
    ++recover_calls;
    if (recover_calls == abort_at_recover) abort.store(true);
    if (recover_calls < 3 || never_recover) {
      why = stopCause(FailureKind::kImuSilent, DeviceRole::kImu, "still silent");
      return false;
    }
    return true;
  }
  hal::Turntable& turntable() override {
    if (turntable_throws) throw std::runtime_error("no turntable configured");
    return *table_;
  }
  hal::ImuSource& imu() override { return *imu_; }
  std::optional<double> truthTableHeading() const override { return plan_.bench.table_heading_deg * kRadPerDeg; }
  std::vector<db::DeviceIdentity> identities() const override { return {{"turntable", "direct"}, {"imu", "direct"}}; }

  int tilt_trial = -1;
  int silent_trial = -1;
  int estop_trial = -1;
  std::optional<int> abort_in_begun;  ///< set the abort flag early in the N-th trial begun (1-based)
  int abort_at_recover = -1;          ///< set the abort flag in the N-th recover() call
  bool never_recover = false;
  std::atomic<bool> abort{false};
  int throwing_imu_trial = -1;
  bool turntable_throws = false;
  int begun = 0;
  int ended = 0;
  int recover_calls = 0;
  hal::sim::SimWorld& world() { return *world_; }

 private:
  const CampaignPlan& plan_;
  std::unique_ptr<hal::sim::SimWorld> world_;
  std::unique_ptr<testing::DirectSimTurntable> table_;
  std::unique_ptr<testing::DirectSimImu> imu_;
};

RunOptions quickOptions(DirectSession& s) {
  RunOptions o;
  o.abort = &s.abort;
  o.suspend_poll_s = 0.001;
  o.store_allan = true;
  return o;
}

TEST(CampaignRunner, RunsEveryPlannedTrialAndStoresItOnce) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  EXPECT_TRUE(s.completed) << s.stop.detail;
  EXPECT_EQ(s.planned, 4);
  EXPECT_EQ(s.finished_now, 4);
  const std::vector<db::FinishedTrial> finished = store.finishedTrials(s.campaign_id);
  ASSERT_EQ(finished.size(), 4u);
  for (const db::FinishedTrial& t : finished) {
    EXPECT_EQ(store.trialSeries(t.row.id).size(), 20u);
    EXPECT_GT(store.recordingInfo(t.row.id).samples, 3900u);  // settle + coarse + fine at 100 Hz
    EXPECT_EQ(t.result.reference_source, db::ReferenceSource::kTruth);
    EXPECT_NEAR(std::remainder(t.result.reference_heading_deg - (30.0 + t.row.azimuth_deg), 360.0), 0.0, 1e-9);
    ASSERT_TRUE(t.result.predicted_sigma_deg.has_value());
    EXPECT_GT(*t.result.predicted_sigma_deg, 0.0);
  }
  EXPECT_EQ(store.campaign(s.campaign_id)->status, db::CampaignStatus::kCompleted);
  // The east gyro before compensation, from the fixed trial; the compensated one needs more than
  // the filter's 60 s convergence skip of fine alignment, which this short plan does not have.
  const std::vector<db::AllanCurveRecord> curves = store.allanCurves(s.campaign_id);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_EQ(curves[0].dataset, "east-gyro before compensation");
  EXPECT_EQ(curves[0].unit, "deg/h");
  EXPECT_GE(curves[0].points.size(), 5u);
}

// A lab link that records what the runner hands it, so the seam is tested without a server.
struct RecordingLab : LabLink {
  struct Publisher : CampaignPublisher {
    explicit Publisher(const RecordingLab& lab) : lab(lab) {}
    void trialStored() override { ++lab.stored; }
    std::vector<std::string> takeNotices() override { return {}; }
    Outcome finish(double, int finished_trials) override {
      lab.finished_trials = finished_trials;
      return {true, "recorded " + std::to_string(lab.stored) + " rounds"};
    }
    const RecordingLab& lab;
  };
  bool isConnection(const std::string&) const override { return true; }
  void requireNoPassword(const std::string&, const std::string&) const override {}
  std::string redactPlanJson(const std::string&) const override { return "{\"redacted\": true}"; }
  std::unique_ptr<CampaignPublisher> publisher(const std::string& db_path, const std::string& uuid,
                                               const std::string& conninfo) const override {
    publisher_args = db_path + " " + uuid + " " + conninfo;
    return std::make_unique<Publisher>(*this);
  }
  // Written through the const interface: what the runner did is the test's record.
  mutable int stored = 0;
  mutable int finished_trials = -1;
  mutable std::string publisher_args;
};

TEST(CampaignRunner, APlanWithPublishToGoesThroughTheProgramsLabLink) {
  CampaignPlan plan = smallPlan();
  plan.publish_to = "postgresql://lab/db";
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  auto lab = std::make_shared<RecordingLab>();
  setLabLink(lab);
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  setLabLink(nullptr);
  EXPECT_TRUE(s.completed) << s.stop.detail;
  // One round for the campaign row, then one per stored trial; the line is the publisher's own.
  EXPECT_EQ(lab->stored, 1 + 4);
  EXPECT_EQ(lab->finished_trials, 4);
  EXPECT_EQ(s.publish_line, "recorded 5 rounds");
  EXPECT_TRUE(s.published_all);
  EXPECT_EQ(lab->publisher_args, ":memory: " + store.campaign(s.campaign_id)->uuid + " postgresql://lab/db");
  EXPECT_EQ(store.campaign(s.campaign_id)->plan_json, "{\"redacted\": true}");
}

TEST(CampaignRunner, APlanWithPublishToIsRefusedBeforeAnythingIsStoredWithoutALabLink) {
  ASSERT_EQ(labLink(), nullptr);
  CampaignPlan plan = smallPlan();
  plan.publish_to = "postgresql://lab/db";
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  try {
    runCampaign(plan, store, session, quickOptions(session));
    ADD_FAILURE() << "ran without a lab link";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "campaign.publish_to: this program has no lab store client, so it cannot publish");
  }
  EXPECT_TRUE(store.campaigns().empty());
}

// A trial whose coarse alignment cannot see north (the plan's filter parameters with an
// ADIS16405-grade ARW of 2.4 deg/√h: an 18-s coarse prediction far above π/√3) starts from the
// capped prior: the runner stores the trial's "prior" event with its others, which is what the
// event log shows. With the reference gyro there is none.
TEST(CampaignRunner, ACappedHeadingPriorIsAStoredEvent) {
  for (bool capped : {true, false}) {
    CampaignPlan plan = smallPlan();
    plan.azimuths_deg = {0.0};
    plan.algorithms = {est::Algorithm::kFixed};
    est::Parameters params = est::Parameters::reference();
    if (capped) params.imu.gyro.arw = 2.4 * kRadPerDeg / 60.0;  // 2.4 deg/√h in rad/√s
    plan.devices.simulation.parameters = parametersToJson(params);
    db::Store store = db::Store::open(":memory:");
    DirectSession session(plan);
    const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
    ASSERT_TRUE(s.completed) << s.stop.detail;
    int priors = 0;
    for (const db::StoredEvent& e : store.events(s.campaign_id))
      priors += e.event.message.rfind("prior: heading prior capped at 103.9 deg", 0) == 0;
    EXPECT_EQ(priors, capped ? 1 : 0) << (capped ? "capped" : "reference gyro");
  }
}

TEST(CampaignRunner, ResumeRunsExactlyTheTrialsNotFinished) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession first(plan);
  first.abort_in_begun = 3;
  const RunSummary a = runCampaign(plan, store, first, quickOptions(first));
  EXPECT_FALSE(a.completed);
  EXPECT_EQ(a.finished_now, 2);
  EXPECT_NE(a.stop.detail.find("aborted"), std::string::npos);
  EXPECT_EQ(store.campaign(a.campaign_id)->status, db::CampaignStatus::kAborted);
  EXPECT_EQ(store.pendingTrials(a.campaign_id).size(), 2u);

  DirectSession second(plan);
  RunOptions o = quickOptions(second);
  o.resume = true;
  const RunSummary b = runCampaign(plan, store, second, o);
  EXPECT_TRUE(b.completed) << b.stop.detail;
  EXPECT_EQ(b.campaign_id, a.campaign_id);
  EXPECT_EQ(b.finished_now, 2);
  EXPECT_EQ(second.begun, 2);
  EXPECT_EQ(store.finishedTrials(a.campaign_id).size(), 4u);
  EXPECT_EQ(store.campaigns().size(), 1u);
}

TEST(CampaignRunner, AFailedGateIsRetriedAndCounted) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.tilt_trial = 1;
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  EXPECT_TRUE(s.completed);
  EXPECT_EQ(s.retries, 1);
  EXPECT_EQ(store.finishedTrials(s.campaign_id).size(), 4u);
  const std::vector<db::TrialRow> rows = store.trials(s.campaign_id);
  EXPECT_EQ(rows.at(1).attempts, 2);
  bool saw_retry = false;
  for (const db::StoredEvent& e : store.events(s.campaign_id)) saw_retry |= e.event.kind == "retry";
  EXPECT_TRUE(saw_retry);
}

TEST(CampaignRunner, ATrialThatFailsEveryAttemptIsGivenUpAndTheCampaignGoesOn) {
  CampaignPlan plan = smallPlan();
  plan.max_attempts = 1;
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.tilt_trial = 0;
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  EXPECT_TRUE(s.completed);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(store.finishedTrials(s.campaign_id).size(), 3u);
  EXPECT_EQ(store.trials(s.campaign_id).at(0).status, db::TrialStatus::kFailed);
  EXPECT_NE(store.trials(s.campaign_id).at(0).last_error.find("tilt"), std::string::npos);
}

TEST(CampaignRunner, ASilentImuSuspendsUntilTheDevicesRecoverThenRetries) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.silent_trial = 0;
  std::vector<std::string> log;
  RunOptions o = quickOptions(session);
  o.log = [&](const std::string& line) { log.push_back(line); };
  const RunSummary s = runCampaign(plan, store, session, o);
  EXPECT_TRUE(s.completed) << s.stop.detail;
  EXPECT_EQ(session.recover_calls, 3);
  EXPECT_EQ(store.finishedTrials(s.campaign_id).size(), 4u);
  bool suspended = false;
  for (const std::string& l : log) suspended |= l.find("suspended: IMU silent") != std::string::npos;
  EXPECT_TRUE(suspended);
}

TEST(CampaignRunner, AnEmergencyStopPausesTheCampaignAndLeavesTheTrialToResume) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.estop_trial = 1;
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  EXPECT_FALSE(s.completed);
  EXPECT_NE(s.stop.detail.find("emergency stop"), std::string::npos) << s.stop.detail;
  EXPECT_EQ(store.campaign(s.campaign_id)->status, db::CampaignStatus::kPaused);
  EXPECT_EQ(store.trials(s.campaign_id).at(1).status, db::TrialStatus::kAborted);
  EXPECT_EQ(store.pendingTrials(s.campaign_id).size(), 3u);
}

TEST(CampaignRunner, AnAbortWhileSuspendedAbortsTheCampaignInsteadOfCompletingIt) {
  // Regression: the abort ended the suspension, and the campaign was then marked completed
  // with its trials unfinished.
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.silent_trial = 0;
  session.never_recover = true;
  session.abort_at_recover = 5;
  const RunSummary s = runCampaign(plan, store, session, quickOptions(session));
  EXPECT_FALSE(s.completed);
  EXPECT_EQ(s.outcome, RunOutcome::kAborted);
  EXPECT_NE(s.stop.detail.find("aborted by the operator"), std::string::npos) << s.stop.detail;
  EXPECT_EQ(store.campaign(s.campaign_id)->status, db::CampaignStatus::kAborted);
  EXPECT_EQ(store.trials(s.campaign_id).at(0).status, db::TrialStatus::kAborted);
  EXPECT_EQ(store.pendingTrials(s.campaign_id, plan.max_attempts).size(), 4u);
  EXPECT_EQ(session.begun, 1);
}

TEST(CampaignRunner, DevicesThatNeverRecoverPauseTheCampaign) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.silent_trial = 0;
  session.never_recover = true;
  RunOptions o = quickOptions(session);
  o.suspend_limit_s = 0.05;
  const RunSummary s = runCampaign(plan, store, session, o);
  EXPECT_FALSE(s.completed);
  EXPECT_EQ(s.outcome, RunOutcome::kPaused);
  EXPECT_NE(s.stop.detail.find("did not recover"), std::string::npos) << s.stop.detail;
  EXPECT_EQ(store.campaign(s.campaign_id)->status, db::CampaignStatus::kPaused);  // docs/bench.md "Suspend"
  EXPECT_EQ(store.trials(s.campaign_id).at(0).status, db::TrialStatus::kAborted);
}

TEST(CampaignRunner, OutcomesTellAllFinishedFromSomeFailed) {
  CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession all(plan);
  EXPECT_EQ(runCampaign(plan, store, all, quickOptions(all)).outcome, RunOutcome::kAllFinished);
  plan.max_attempts = 1;
  DirectSession some(plan);
  some.tilt_trial = 0;
  const RunSummary s = runCampaign(plan, store, some, quickOptions(some));
  EXPECT_TRUE(s.completed);
  EXPECT_EQ(s.outcome, RunOutcome::kSomeFailed);
  EXPECT_EQ(s.failed_total, 1);
}

TEST(CampaignRunner, ACampaignOwnedByAnotherProcessIsRefusedBeforeAnythingIsWritten) {
  const CampaignPlan plan = smallPlan();
  char dir[] = "/tmp/nfrunner-XXXXXX";
  ASSERT_NE(mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/owned.db";
  RunSummary a;
  {
    // Closed before the fork: an SQLite connection must not be carried into a child.
    db::Store store = db::Store::open(path);
    DirectSession first(plan);
    first.abort_in_begun = 2;
    a = runCampaign(plan, store, first, quickOptions(first));
    ASSERT_FALSE(a.completed);
    EXPECT_TRUE(store.locks().empty()) << "the run released its lock";
  }

  // Another live process takes the campaign and keeps it until the pipe closes.
  int ready[2];
  int release[2];
  ASSERT_EQ(pipe(ready), 0);
  ASSERT_EQ(pipe(release), 0);
  const pid_t child = fork();
  if (child == 0) {
    close(ready[0]);
    close(release[1]);
    db::Store other = db::Store::open(path);
    const char c = other.tryLock("campaign:" + std::to_string(a.campaign_id)) ? 'n' : 'y';
    if (write(ready[1], &c, 1) != 1) _exit(3);
    char x;
    (void)!read(release[0], &x, 1);
    _exit(0);
  }
  close(ready[1]);
  close(release[0]);
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  ASSERT_EQ(c, 'y');
  db::Store store = db::Store::open(path);
  const std::size_t events = store.events(a.campaign_id).size();
  const std::vector<db::TrialRow> before = store.trials(a.campaign_id);
  DirectSession second(plan);
  RunOptions o = quickOptions(second);
  o.resume = true;
  try {
    runCampaign(plan, store, second, o);
    ADD_FAILURE() << "a campaign owned by another process was resumed";
  } catch (const OwnedElsewhere& e) {
    EXPECT_NE(std::string(e.what()).find("campaign " + std::to_string(a.campaign_id) +
                                         " is owned by another nfbench process (pid " + std::to_string(child)),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(second.begun, 0);
  EXPECT_EQ(store.events(a.campaign_id).size(), events);
  const std::vector<db::TrialRow> after = store.trials(a.campaign_id);
  ASSERT_EQ(after.size(), before.size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].status, before[i].status);
    EXPECT_EQ(after[i].attempts, before[i].attempts);
  }
  close(release[1]);
  waitpid(child, nullptr, 0);
  std::filesystem::remove_all(dir);
}

// After an attempt, let simulated time run on: a table that was sent stop comes to rest.
double rateAfter(hal::sim::SimWorld& w, double seconds) {
  const auto n = static_cast<int>(seconds * w.config().sample_rate);
  for (int i = 0; i < n; ++i) w.nextSample();
  return w.tableState().rate;
}

// The stop cause from the HAL to the store: the IMU's HalError is the trial's cause (its kind, the
// device, the HAL's kind, the line), the failed-trial event carries it; giving up on the devices is
// the run's cause (the session's last one, marked unrecovered), the paused trial's row and the
// pause event carry that; a file reopened later reads back the same values and severities.
TEST(CampaignRunner, AHalErrorTravelsAsAStopCauseToTheSummaryTheStoreAndTheEvents) {
  CampaignPlan plan = smallPlan();
  plan.azimuths_deg = {0.0};
  plan.algorithms = {est::Algorithm::kContinuousExt};
  const std::string path =
      (std::filesystem::temp_directory_path() / ("nf-stopcause-" + std::to_string(getpid()) + ".db")).string();
  std::filesystem::remove(path);
  StopCause trial_cause;
  RunSummary s;
  {
    db::Store store = db::Store::open(path);
    DirectSession session(plan);
    session.throwing_imu_trial = 0;
    session.never_recover = true;
    RunOptions o = quickOptions(session);
    o.suspend_limit_s = 0.05;
    o.trial_done = [&](db::RowId, const TrialResult& r) { trial_cause = r.cause; };
    s = runCampaign(plan, store, session, o);
  }
  EXPECT_EQ(trial_cause.kind, FailureKind::kImu);
  EXPECT_EQ(trial_cause.device, DeviceRole::kImu);
  EXPECT_EQ(trial_cause.hal_error, hal::HalErrorKind::kSystem);
  EXPECT_EQ(trial_cause.detail, "IMU: recvmsg: EIO");
  EXPECT_EQ(s.outcome, RunOutcome::kPaused);
  EXPECT_TRUE(s.stop.unrecovered);
  EXPECT_EQ(s.stop.kind, FailureKind::kImuSilent);  // the fake session's last word
  EXPECT_EQ(s.stop.device, DeviceRole::kImu);
  EXPECT_EQ(s.stop.detail, "devices did not recover within 0 s: still silent");

  db::OpenMode read;
  read.read_only = true;
  read.create_if_missing = false;
  const db::Store reopened = db::Store::open(path, read);
  const db::TrialRow row = reopened.trials(s.campaign_id).at(0);
  ASSERT_TRUE(row.stop_cause);
  EXPECT_EQ(fromStored(*row.stop_cause), s.stop);
  EXPECT_EQ(row.last_error, s.stop.detail);
  std::optional<StopCause> failed_event, pause_event;
  for (const db::StoredEvent& e : reopened.events(s.campaign_id)) {
    const bool alarm = e.event.severity == db::EventSeverity::kAlarm;
    if (e.event.kind == "trial" && e.event.cause) {
      failed_event = fromStored(*e.event.cause);
      EXPECT_TRUE(alarm) << e.event.message;
    }
    if (e.event.kind == "fault") {
      EXPECT_TRUE(alarm) << e.event.message;
    }
    if (e.event.kind == "pause") {
      ASSERT_TRUE(e.event.cause) << e.event.message;
      pause_event = fromStored(*e.event.cause);
      EXPECT_FALSE(alarm);
    }
    if (e.event.kind == "info") {
      EXPECT_FALSE(alarm) << e.event.message;
    }
  }
  ASSERT_TRUE(failed_event);
  EXPECT_EQ(*failed_event, trial_cause);
  ASSERT_TRUE(pause_event);
  EXPECT_EQ(*pause_event, s.stop);
  std::filesystem::remove(path);
}

TEST(CampaignRunner, AnImuThatThrowsFailsTheTrialAsAnImuFailureSuspendsAndRetries) {
  CampaignPlan plan = smallPlan();
  plan.azimuths_deg = {0.0};
  plan.algorithms = {est::Algorithm::kContinuousExt};
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.throwing_imu_trial = 0;
  std::vector<FailureKind> kinds;
  RunOptions o = quickOptions(session);
  o.trial_done = [&](db::RowId, const TrialResult& r) { kinds.push_back(r.cause.kind); };
  const RunSummary s = runCampaign(plan, store, session, o);
  EXPECT_TRUE(s.completed) << s.stop.detail;
  ASSERT_EQ(kinds.size(), 2u);
  EXPECT_EQ(kinds[0], FailureKind::kImu);
  EXPECT_EQ(kinds[1], FailureKind::kNone);
  EXPECT_EQ(session.recover_calls, 3);  // device trouble: suspended until the devices recover
  EXPECT_EQ(session.ended, session.begun);
  bool saw = false;
  for (const db::StoredEvent& e : store.events(s.campaign_id))
    saw |= e.event.message.find("IMU: recvmsg: EIO") != std::string::npos;
  EXPECT_TRUE(saw);
}

TEST(CampaignRunner, AStoreThatThrowsMidCommitIsAnInternalFailureAndTheTableIsStopped) {
  CampaignPlan plan = smallPlan();
  plan.azimuths_deg = {0.0};
  plan.algorithms = {est::Algorithm::kContinuousExt};
  const std::string path = ::testing::TempDir() + "runner-store-throws.db";
  std::remove(path.c_str());
  db::Store store = db::Store::open(path);
  {
    // finishTrial's transaction writes the trial row and its series before the recording: the
    // failure comes in the middle of the commit. Added after the open: Store::open refuses a file
    // with a trigger nfbench does not create.
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    raw.exec(
        "CREATE TRIGGER fail_recording BEFORE INSERT ON imu_recordings BEGIN SELECT RAISE(ABORT, 'disk full'); END");
  }
  DirectSession session(plan);
  std::vector<FailureKind> kinds;
  RunOptions o = quickOptions(session);
  o.trial_done = [&](db::RowId, const TrialResult& r) { kinds.push_back(r.cause.kind); };
  const RunSummary s = runCampaign(plan, store, session, o);
  EXPECT_EQ(s.failed, 1);
  ASSERT_EQ(kinds.size(), 2u);  // both attempts
  EXPECT_EQ(kinds[0], FailureKind::kInternal);
  EXPECT_EQ(kinds[1], FailureKind::kInternal);
  EXPECT_EQ(session.recover_calls, 0);  // not the devices' fault: no suspend
  EXPECT_EQ(session.ended, session.begun);
  const db::TrialRow row = store.trials(s.campaign_id).at(0);
  EXPECT_EQ(row.status, db::TrialStatus::kFailed);
  EXPECT_EQ(row.last_error.rfind("internal error: the trial could not be stored: ", 0), 0u) << row.last_error;
  EXPECT_NE(row.last_error.find("disk full"), std::string::npos) << row.last_error;
  EXPECT_TRUE(store.finishedTrials(s.campaign_id).empty());
  EXPECT_TRUE(store.trialSeries(row.id).empty());  // the transaction was rolled back
  EXPECT_EQ(rateAfter(session.world(), 5.0), 0.0);
  std::remove(path.c_str());
}

TEST(CampaignRunner, AnExceptionOutsideTheTrialStillEndsTheDeviceSession) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  session.turntable_throws = true;
  EXPECT_THROW(runCampaign(plan, store, session, quickOptions(session)), std::runtime_error);
  EXPECT_EQ(session.begun, 1);
  EXPECT_EQ(session.ended, 1);
}

TEST(CampaignRunner, ResumeWithoutAnUnfinishedCampaignIsRefused) {
  const CampaignPlan plan = smallPlan();
  db::Store store = db::Store::open(":memory:");
  DirectSession session(plan);
  RunOptions o = quickOptions(session);
  o.resume = true;
  EXPECT_THROW(runCampaign(plan, store, session, o), std::runtime_error);
  EXPECT_TRUE(store.campaigns().empty());
}

TEST(ScoreTrials, MeanOfTrialsIsTheInverseVarianceWeightedMeanOfTheTableZeroEstimates) {
  std::vector<db::FinishedTrial> trials(3);
  const double zero[] = {10.0, 10.4, 9.0};  // table-zero estimates
  const double sigma[] = {0.1, 0.2, 1.0};   // predicted σ
  const double azimuth[] = {0.0, 60.0, 120.0};
  for (int i = 0; i < 3; ++i) {
    trials[i].row.azimuth_deg = azimuth[i];
    trials[i].result.reference_source = db::ReferenceSource::kMeanOfTrials;
    trials[i].result.final_heading_deg = zero[i] + azimuth[i];
    trials[i].result.predicted_sigma_deg = sigma[i];
  }
  // For estimates this close the circular mean equals the linear one to ~1e-6 deg.
  double wsum = 0.0, sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    wsum += 1.0 / (sigma[i] * sigma[i]);
    sum += zero[i] / (sigma[i] * sigma[i]);
  }
  const double mean = sum / wsum;
  const std::vector<ScoredTrial> scored = scoreTrials(trials);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(scored[i].heading_error_deg, zero[i] - mean, 1e-5);
    EXPECT_NEAR(scored[i].reference_heading_deg, mean + azimuth[i], 1e-5);
  }
}

}  // namespace
}  // namespace nf::bench
