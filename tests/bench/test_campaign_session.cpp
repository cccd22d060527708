// The campaign session both front ends drive (nfbench run, the GUI's bench worker): the plan and its
// parameter file read once, the unit under test and the speed set on the plan itself, pause,
// resume and abort through the session, and the emergency stop and the device observer reaching the
// running trial's turntable.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "direct_sim_devices.h"
#include "nf/bench/campaign_session.h"
#include "nf/bench/parameter_file.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "small_campaign.h"
#include "temp_dir.h"

namespace nf::bench {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

using units::kRadPerDeg;

CampaignPlan smallPlan() {
  return testing::smallPlan("session test", {est::Algorithm::kFixed}, 1);
}

void writeFile(const fs::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

/// A parameter set unlike the reference one, so a run that used the reference set instead of the
/// file's would store other parameters.
est::Parameters fileParameters() {
  est::Parameters p = est::Parameters::reference();
  p.imu.gyro.arw *= 1.5;
  return p;
}

/// The plan file `plan.json` with its parameters_file `params.json` beside it.
fs::path writePlanWithParameterFile(const testing::TempDir& dir) {
  CampaignPlan plan = smallPlan();
  plan.devices.simulation.parameters_file = "params.json";
  writeFile(dir / "params.json", parametersToJson(fileParameters()).dump(2));
  writeFile(dir / "plan.json", campaignPlanToJson(plan).dump(2));
  return dir / "plan.json";
}

/// Direct simulated devices (no protocol stacks), a fresh world per attempt.
class DirectDevices : public DeviceSession {
 public:
  explicit DirectDevices(const CampaignPlan& plan) : plan_(plan) {}
  void beginTrial(const TrialSpec& spec, int attempt) override {
    ++begun;
    hal::sim::SimWorldConfig c = hal::sim::SimWorldConfig::reference(2000 + spec.index * 10 + attempt);
    c.table_heading = plan_.bench.table_heading_deg * kRadPerDeg;
    world_ = std::make_unique<hal::sim::SimWorld>(c);
    table_ = std::make_unique<testing::DirectSimTurntable>(*world_);
    imu_ = std::make_unique<testing::DirectSimImu>(*world_);
  }
  void endTrial() override { ++ended; }
  bool recover(StopCause&) override { return true; }
  hal::Turntable& turntable() override { return *table_; }
  hal::ImuSource& imu() override { return *imu_; }
  std::optional<double> truthTableHeading() const override { return plan_.bench.table_heading_deg * kRadPerDeg; }
  std::vector<db::DeviceIdentity> identities() const override { return {{"turntable", "direct"}, {"imu", "direct"}}; }

  std::atomic<int> begun{0};
  std::atomic<int> ended{0};

 private:
  CampaignPlan plan_;
  std::unique_ptr<hal::sim::SimWorld> world_;
  std::unique_ptr<testing::DirectSimTurntable> table_;
  std::unique_ptr<testing::DirectSimImu> imu_;
};

RunOptions quickOptions() {
  RunOptions o;
  o.suspend_poll_s = 0.001;
  o.store_allan = false;
  return o;
}

/// Waits up to 30 s for `done`, checking every millisecond.
template <typename Done>
bool waitFor(Done done) {
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

TEST(PlanFile, RelativeNamesResolveAgainstThePlanFilesDirectory) {
  EXPECT_EQ(planDirOf("plan.json"), ".");
  EXPECT_EQ(planDirOf(""), ".");
  EXPECT_EQ(planDirOf("lab/plans/plan.json"), "lab/plans");
  EXPECT_EQ(planDirOf("/abs/plan.json"), "/abs");
  testing::TempDir dir;
  const fs::path path = writePlanWithParameterFile(dir);
  const PlanFile file = readPlanFile(path.string());
  EXPECT_EQ(file.dir, path.parent_path().string());
  EXPECT_EQ(file.path, path.string());
  EXPECT_EQ(file.plan.devices.simulation.parameters_file, "params.json");
}

// The parameter file is read when the session is made and never again: gone before the run, the
// run still runs with its values (a runner that computed the parameters itself would fail to
// read it, or, resolved against another directory, store the reference set).
TEST(CampaignSession, ReadsThePlanAndItsParameterFileOnce) {
  testing::TempDir dir;
  const fs::path path = writePlanWithParameterFile(dir);
  CampaignSession session(readPlanFile(path.string()));
  fs::remove(dir / "params.json");
  fs::remove(path);
  EXPECT_DOUBLE_EQ(session.parameters().imu.gyro.arw, fileParameters().imu.gyro.arw);
  // The real simulated devices, opened from the session's own parameters.
  session.setForceSimulated(true);
  session.open((dir / "c.db").string());
  const RunSummary s = session.run(quickOptions());
  ASSERT_TRUE(s.completed) << s.stop.detail;
  const db::Store store = db::Store::open((dir / "c.db").string());
  const nlohmann::json stored = nlohmann::json::parse(store.campaign(s.campaign_id)->parameters_json);
  EXPECT_EQ(stored.at("gyro"), parametersToJson(fileParameters()).at("gyro"));
  EXPECT_NE(stored.at("gyro"), parametersToJson(est::Parameters::reference()).at("gyro"));
  EXPECT_EQ(session.report(s).report.trials.size(), 2u);
}

// A trial that fails on a device suspends the run until the devices recover; the simulated
// session has no devices between trials, and the session must not ask it for a turntable then.
TEST(CampaignSession, RecoversFromADeviceFaultOfTheSimulatedDevices) {
  testing::TempDir dir;
  CampaignPlan plan = smallPlan();
  plan.max_attempts = 2;
  CampaignSession session(PlanFile{plan, ".", ""});
  session.addSimFault("turntable-drop:0:25");
  session.open((dir / "c.db").string());
  std::vector<std::string> log;
  RunOptions o = quickOptions();
  o.log = [&](const std::string& line) { log.push_back(line); };
  const RunSummary s = session.run(o);
  EXPECT_TRUE(s.completed) << s.stop.detail;
  EXPECT_EQ(s.finished_now, 2);
  EXPECT_EQ(s.retries, 1);
  bool suspended = false;
  for (const std::string& line : log) suspended |= line.rfind("suspended: ", 0) == 0;
  EXPECT_TRUE(suspended);
}

TEST(CampaignSession, ABadParameterFileIsRefusedNamingThePlanAndTheField) {
  testing::TempDir dir;
  const fs::path path = writePlanWithParameterFile(dir);
  fs::remove(dir / "params.json");
  try {
    CampaignSession session(readPlanFile(path.string()));
    FAIL() << "a missing parameter file was accepted";
  } catch (const ConfigError& e) {
    const std::string want = path.string() + ": campaign.devices.simulation.parameters_file: ";
    EXPECT_EQ(std::string(e.what()).substr(0, want.size()), want) << e.what();
    EXPECT_EQ(e.field(), "campaign.devices.simulation.parameters_file");
    // loadCampaignPlan refuses the same file with the same words.
    try {
      loadCampaignPlan(path.string());
      FAIL() << "loadCampaignPlan accepted it";
    } catch (const ConfigError& again) {
      EXPECT_STREQ(again.what(), e.what());
    }
  }
}

// --uut-model/--uut-serial/--operator are set on the plan itself: the stored plan is the one the
// plan's reader makes of a file that has them, and a bad value is refused with the reader's words.
TEST(CampaignSession, TheUnitUnderTestIsSetOnThePlanAndCheckedAsTheReaderChecksIt) {
  CampaignSession session(PlanFile{smallPlan(), ".", ""});
  session.setUnitUnderTest(std::string("FOG-3000, rev B"), std::nullopt, std::string("A. Lab"));
  nlohmann::json doc = campaignPlanToJson(smallPlan());
  doc["unit_under_test"]["model"] = "FOG-3000, rev B";
  doc["operator"] = "A. Lab";
  EXPECT_EQ(session.storedPlanJson(), campaignPlanToJson(campaignPlanFromJson(doc)).dump(2));

  for (const auto& [field, value] : {std::pair<std::string, std::string>{"operator", std::string(201, 'x')},
                                     {"model", "SN\t1"},
                                     {"serial", std::string(201, 's')}}) {
    nlohmann::json bad = campaignPlanToJson(smallPlan());
    if (field == "operator") {
      bad["operator"] = value;
    } else {
      bad["unit_under_test"][field] = value;
    }
    std::string reader_says;
    try {
      campaignPlanFromJson(bad, "--uut-model/--uut-serial/--operator");
    } catch (const ConfigError& e) {
      reader_says = e.what();
    }
    ASSERT_FALSE(reader_says.empty()) << field;
    const std::string before = session.storedPlanJson();
    try {
      session.setUnitUnderTest(field == "model" ? std::optional<std::string>(value) : std::nullopt,
                               field == "serial" ? std::optional<std::string>(value) : std::nullopt,
                               field == "operator" ? std::optional<std::string>(value) : std::nullopt);
      ADD_FAILURE() << field << " = '" << value << "' was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.what(), reader_says);
    }
    EXPECT_EQ(session.storedPlanJson(), before) << "a refused value changed the plan";
  }
}

// A faster run is the same campaign: the speed changes the run's plan, not the stored one, which
// --resume looks the campaign up by.
TEST(CampaignSession, TheSpeedIsTheRunsNotTheStoredPlans) {
  CampaignPlan paced = smallPlan();
  paced.devices.simulation.speed = 10.0;
  CampaignSession session(PlanFile{paced, ".", ""});
  const std::string stored = session.storedPlanJson();
  session.setSimulationSpeed(0.0);
  EXPECT_EQ(session.plan().devices.simulation.speed, 0.0);
  EXPECT_EQ(session.storedPlanJson(), stored);
  EXPECT_EQ(stored, campaignPlanToJson(paced).dump(2));
}

TEST(CampaignSession, SimFaultsAreCheckedAgainstThePlan) {
  CampaignSession session(PlanFile{smallPlan(), ".", ""});
  session.addSimFault("estop:1:5");                                    // the plan's devices are simulated
  EXPECT_THROW(session.addSimFault("estop:2:5"), std::runtime_error);  // two trials: 0..1
  EXPECT_THROW(session.addSimFault("estop:0:100000"), std::runtime_error);
  CampaignPlan real = smallPlan();
  real.devices.turntable.kind = TurntableKind::kModbus;
  real.devices.turntable.url = "tcp://127.0.0.1:1502";
  CampaignSession lab(PlanFile{real, ".", ""});
  EXPECT_THROW(lab.addSimFault("estop:0:5"), std::runtime_error);
  lab.setForceSimulated(true);
  EXPECT_NO_THROW(lab.addSimFault("estop:0:5"));
}

// Pause before the first trial holds the run (the store says paused) until resume(); abort() ends
// it, resumable.
TEST(CampaignSession, PausesResumesAndAbortsThroughTheSession) {
  const CampaignPlan plan = smallPlan();
  CampaignSession session(PlanFile{plan, ".", ""});
  auto devices = std::make_unique<DirectDevices>(plan);
  DirectDevices& direct = *devices;
  session.open(db::Store::open(":memory:"), std::move(devices));
  std::mutex mutex;
  std::vector<std::string> events;
  std::atomic<bool> paused_seen{false};
  std::atomic<int> trials_done{0};
  RunOptions o = quickOptions();
  o.event = [&](const db::EventRecord& e) {
    // The runner's own events; the trial's (kind "info" with its phases) are not this test's.
    if (e.kind == "info" && e.message.find(':') != std::string::npos) return;
    std::lock_guard<std::mutex> lock(mutex);
    events.push_back(e.kind);
  };
  o.progress = [&](const RunProgress& p) {
    if (p.phase == "paused") paused_seen = true;
  };
  o.trial_done = [&](db::RowId, const TrialResult&) {
    // Abort once the first trial is done: the second one never starts.
    if (++trials_done == 1) session.abort();
  };
  session.pause();
  EXPECT_TRUE(session.paused());
  RunSummary s;
  std::thread run([&] { s = session.run(o); });
  ASSERT_TRUE(waitFor([&] { return paused_seen.load(); }));
  std::this_thread::sleep_for(100ms);
  EXPECT_EQ(direct.begun.load(), 0) << "a trial began while paused";
  session.resume();
  EXPECT_FALSE(session.paused());
  run.join();
  EXPECT_EQ(s.outcome, RunOutcome::kAborted) << s.stop.detail;
  EXPECT_EQ(s.finished_now, 1);
  EXPECT_EQ(direct.begun.load(), 1);
  EXPECT_EQ(s.stop.detail, "aborted by the operator");
  const std::vector<std::string> want = {"campaign", "pause", "resume", "trial", "trial", "abort"};
  EXPECT_EQ(events, want);
}

// A signal (a logout's SIGHUP) mid-trial is not the operator: the aborted trial, the run's stop and
// the stored trail name the signal, so an auditor does not read "aborted by the operator".
TEST(CampaignSession, ASignalsAbortNamesTheSignalNotTheOperator) {
  const CampaignPlan plan = smallPlan();
  CampaignSession session(PlanFile{plan, ".", ""});
  session.open(db::Store::open(":memory:"), std::make_unique<DirectDevices>(plan));
  std::mutex mutex;
  std::vector<db::EventRecord> aborts;
  std::optional<StopCause> trial_cause;
  RunOptions o = quickOptions();
  o.progress = [&](const RunProgress& p) {
    if (p.trial_fraction > 0.2) session.abort(SIGHUP);
  };
  o.event = [&](const db::EventRecord& e) {
    std::lock_guard<std::mutex> lock(mutex);
    if (e.kind == "abort") aborts.push_back(e);
  };
  o.trial_done = [&](db::RowId, const TrialResult& r) { trial_cause = r.cause; };
  const RunSummary s = session.run(o);
  EXPECT_EQ(s.outcome, RunOutcome::kAborted) << s.stop.detail;
  EXPECT_EQ(s.stop.kind, FailureKind::kAborted);
  EXPECT_EQ(s.stop.action, "SIGHUP");
  EXPECT_EQ(s.stop.device, DeviceRole::kNone) << "a signal is not the operator";
  EXPECT_EQ(s.stop.detail, "aborted by SIGHUP sent to the program");
  ASSERT_TRUE(trial_cause.has_value()) << "the trial never ended";
  EXPECT_EQ(trial_cause->action, "SIGHUP");
  EXPECT_EQ(trial_cause->detail, "aborted by SIGHUP sent to the program");
  ASSERT_FALSE(aborts.empty());
  ASSERT_TRUE(aborts.back().cause.has_value());
  EXPECT_EQ(aborts.back().cause->action, "SIGHUP");
  EXPECT_EQ(aborts.back().cause->device, "");
  EXPECT_EQ(abortCause(SIGTERM).detail, "aborted by SIGTERM sent to the program");
  EXPECT_EQ(abortCause(0).device, DeviceRole::kOperator);
}

// Records what the observer sees, and holds the run at the trial's kHoldAtRead-th table read (the
// move commanded: the trial's next poll finds the latch) until the test has pressed the e-stop from
// its own thread.
class HoldingObserver : public DeviceObserver {
 public:
  static constexpr int kHoldAtRead = 3;
  void trialStarted(const hal::Turntable& table, const hal::ImuSource& imu) override {
    ++started;
    table_identity = table.identity();
    imu_rate_hz = imu.sampleRate();
  }
  void tableRead(const hal::TurntableStatus&) override {
    if (++reads != kHoldAtRead) return;
    std::unique_lock<std::mutex> lock(mutex_);
    reached_ = true;
    changed_.notify_all();
    changed_.wait_for(lock, 30s, [this] { return released_; });
  }
  void trialEnding(const hal::ImuSource&) override { ++ending; }
  void release() {
    std::lock_guard<std::mutex> lock(mutex_);
    released_ = true;
    changed_.notify_all();
  }
  bool waitReached() {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, 30s, [this] { return reached_; });
  }

  std::atomic<int> started{0};
  std::atomic<int> reads{0};
  std::atomic<int> ending{0};
  std::string table_identity;
  double imu_rate_hz = 0.0;

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  bool reached_ = false;
  bool released_ = false;
};

TEST(CampaignSession, EmergencyStopReachesTheRunningTrialsTurntable) {
  const CampaignPlan plan = smallPlan();
  CampaignSession session(PlanFile{plan, ".", ""});
  session.open(db::Store::open(":memory:"), std::make_unique<DirectDevices>(plan));
  HoldingObserver observer;
  session.setDeviceObserver(&observer);
  RunSummary s;
  std::thread run([&] { s = session.run(quickOptions()); });
  ASSERT_TRUE(observer.waitReached());
  EXPECT_TRUE(session.emergencyStop());  // the trial holds its turntable
  observer.release();
  run.join();
  // The table's own latch stopped the trial, and the runner paused the campaign for the operator.
  EXPECT_EQ(s.outcome, RunOutcome::kPaused) << s.stop.detail;
  EXPECT_EQ(s.stop.detail.rfind("emergency stop", 0), 0u) << s.stop.detail;
  EXPECT_EQ(s.finished_now, 0);
  EXPECT_EQ(observer.started.load(), 1);
  EXPECT_EQ(observer.ending.load(), 1);
  EXPECT_GE(observer.reads.load(), 1);
  EXPECT_EQ(observer.table_identity, "direct sim turntable");
  EXPECT_DOUBLE_EQ(observer.imu_rate_hz, 100.0);
  // After the run no trial holds a table.
  EXPECT_FALSE(session.emergencyStop());
}

// Between trials there is no table to stop: the e-stop aborts the run before any trial moves one.
TEST(CampaignSession, EmergencyStopBetweenTrialsAbortsTheRun) {
  const CampaignPlan plan = smallPlan();
  CampaignSession session(PlanFile{plan, ".", ""});
  auto devices = std::make_unique<DirectDevices>(plan);
  DirectDevices& direct = *devices;
  session.open(db::Store::open(":memory:"), std::move(devices));
  EXPECT_FALSE(session.emergencyStop());
  const RunSummary s = session.run(quickOptions());
  EXPECT_EQ(s.outcome, RunOutcome::kAborted) << s.stop.detail;
  EXPECT_EQ(direct.begun.load(), 0);
}

}  // namespace
}  // namespace nf::bench
