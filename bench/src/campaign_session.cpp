// One campaign run for the CLI and the GUI (campaign_session.h).
#include "nf/bench/campaign_session.h"

#include <stdexcept>
#include <utility>

namespace nf::bench {

// The session's devices as the runner sees them: every call goes to the opened session, and the
// session learns from the calls what the trial holds. Between beginTrial and endTrial the trial's
// turntable is published to emergencyStop(); the observer sees the devices come and go and every
// status the trial reads, so a display needs no second Modbus master polling the campaign's table.
// All on the run's thread, where the trial and its callbacks run.
class CampaignSession::WatchedDevices final : public DeviceSession {
 public:
  WatchedDevices(CampaignSession& owner, std::unique_ptr<DeviceSession> inner)
      : owner_(owner), inner_(std::move(inner)), table_(*this) {}
  ~WatchedDevices() override { owner_.setTrialTurntable(nullptr); }

  void beginTrial(const TrialSpec& spec, int attempt) override {
    owner_.setTrialTurntable(nullptr);
    in_trial_ = false;
    inner_->beginTrial(spec, attempt);
    owner_.setTrialTurntable(&inner_->turntable());
    in_trial_ = true;
    if (owner_.observer_) owner_.observer_->trialStarted(inner_->turntable(), inner_->imu());
  }
  void endTrial() override {
    owner_.setTrialTurntable(nullptr);
    if (in_trial_ && owner_.observer_) {
      owner_.observer_->trialEnding(observed_unit_ ? inner_->unitImu(*observed_unit_) : inner_->imu());
    }
    in_trial_ = false;
    observed_unit_.reset();
    inner_->endTrial();
  }
  // Recovering, no trial holds the table: an e-stop aborts the run. The table is published again
  // by the next beginTrial, not here: a simulated session has no devices between trials, and its
  // turntable() must not be asked for one.
  bool recover(StopCause& why) override {
    owner_.setTrialTurntable(nullptr);
    return inner_->recover(why);
  }
  hal::Turntable& turntable() override { return table_; }
  hal::ImuSource& imu() override { return inner_->imu(); }
  std::optional<double> truthTableHeading() const override { return inner_->truthTableHeading(); }
  std::vector<db::DeviceIdentity> identities() const override { return inner_->identities(); }
  std::optional<db::BusLog> takeBusLog() override { return inner_->takeBusLog(); }
  std::vector<std::string> exclusiveResources() const override { return inner_->exclusiveResources(); }
  std::optional<std::string> replayedLog() const override { return inner_->replayedLog(); }
  void beginUnitsTrial(const TrialSpec& spec, const std::vector<int>& attempts) override {
    owner_.setTrialTurntable(nullptr);
    in_trial_ = false;
    inner_->beginUnitsTrial(spec, attempts);
    owner_.setTrialTurntable(&inner_->turntable());
    in_trial_ = true;
    if (owner_.observer_) owner_.observer_->trialStarted(inner_->turntable(), inner_->unitImu(firstUnit(attempts)));
    observed_unit_ = firstUnit(attempts);
  }
  int unitCount() const override { return inner_->unitCount(); }
  hal::ImuSource& unitImu(int unit) override { return inner_->unitImu(unit); }
  bool sharesPolls() const override { return inner_->sharesPolls(); }
  bool latchCountsUnit(int unit) const override { return inner_->latchCountsUnit(unit); }
  void unitDone(int unit) override { inner_->unitDone(unit); }

 private:
  static int firstUnit(const std::vector<int>& attempts) {
    for (std::size_t i = 0; i < attempts.size(); ++i) {
      if (attempts[i] > 0) return static_cast<int>(i);
    }
    return 0;
  }
  // The trial's turntable: every call goes to the session's, and each status it reads is observed.
  class ObservedTurntable final : public hal::Turntable {
   public:
    explicit ObservedTurntable(WatchedDevices& s) : s_(s) {}
    void connect() override { t().connect(); }
    void disconnect() override { t().disconnect(); }
    bool isConnected() const override { return s_.inner_->turntable().isConnected(); }
    void moveTo(double angle_rad) override { t().moveTo(angle_rad); }
    void runAtRate(double rate_rad_s) override { t().runAtRate(rate_rad_s); }
    void stop() override { t().stop(); }
    void emergencyStop() override { t().emergencyStop(); }
    void clearFault() override { t().clearFault(); }
    void home() override { t().home(); }
    void setAccelLimit(double accel_rad_s2) override { t().setAccelLimit(accel_rad_s2); }
    hal::TurntableStatus status() override {
      const hal::TurntableStatus st = t().status();
      if (s_.owner_.observer_) s_.owner_.observer_->tableRead(st);
      return st;
    }
    void setHeartbeat(bool enabled) override { t().setHeartbeat(enabled); }
    std::uint64_t linkLosses() const override { return s_.inner_->turntable().linkLosses(); }
    std::string identity() const override { return s_.inner_->turntable().identity(); }

   private:
    hal::Turntable& t() { return s_.inner_->turntable(); }
    WatchedDevices& s_;
  };

  CampaignSession& owner_;
  std::unique_ptr<DeviceSession> inner_;
  ObservedTurntable table_;
  bool in_trial_ = false;
  std::optional<int> observed_unit_;  // several units: the unit the observer watches
};

CampaignSession::CampaignSession(PlanFile file)
    : file_(std::move(file)), stored_speed_(file_.plan.devices.simulation.speed), params_(planFileParameters(file_)) {
  // Each unit's parameters, once (its own parameters_file read here, refused as the plan's is).
  if (hasUnits(file_.plan)) {
    for (const UnitConfig& u : file_.plan.units) unit_params_.push_back(unitParameters(file_.plan, u, file_.dir));
  }
}

CampaignSession::~CampaignSession() = default;

void CampaignSession::setUnitUnderTest(const std::optional<std::string>& model,
                                       const std::optional<std::string>& serial,
                                       const std::optional<std::string>& operator_name) {
  bench::setUnitUnderTest(file_.plan, model, serial, operator_name, "--uut-model/--uut-serial/--operator");
}

void CampaignSession::setUnitSerials(const std::vector<UnitUnderTest>& units) {
  bench::setUnitSerials(file_.plan, units, "unit serials");
}

void CampaignSession::setSimulationSpeed(double speed) {
  file_.plan.devices.simulation.speed = speed;
}

bool CampaignSession::simulated() const {
  return runsSimulated(file_.plan, force_simulated_);
}

void CampaignSession::addSimFault(const std::string& text) {
  const SimFault f = parseSimFault(text);
  const CampaignPlan& plan = file_.plan;
  // A fault that cannot fire would make a test pass for the wrong reason.
  if (!simulated()) {
    throw std::runtime_error("--sim-fault '" + text +
                             "': the plan's devices are real; faults go into simulated "
                             "devices only (add --sim)");
  }
  const int units = static_cast<int>(planUnits(plan).size());
  if (f.unit >= units) {
    throw std::runtime_error("--sim-fault '" + text + "': unit " + std::to_string(f.unit + 1) +
                             " is beyond the plan's " + std::to_string(units) + " unit(s)");
  }
  const std::size_t plan_trials = planTrials(plan).size();
  if (static_cast<std::size_t>(f.trial_index) >= plan_trials) {
    throw std::runtime_error("--sim-fault '" + text + "': trial " + std::to_string(f.trial_index) +
                             " is beyond the plan's " + std::to_string(plan_trials) + " trials (0.." +
                             std::to_string(plan_trials - 1) + ")");
  }
  const double longest_s = plan.devices.turntable.move_timeout_s * 2 + plan.durations.settle_s +
                           plan.durations.coarse_s + plan.durations.fine_s;
  if (f.at_s > longest_s) {
    throw std::runtime_error("--sim-fault '" + text + "': time " + std::to_string(f.at_s) +
                             " s is beyond the longest trial of the plan (" + std::to_string(longest_s) + " s)");
  }
  device_options_.sim_faults.push_back(f);
}

std::string CampaignSession::storedPlanJson() const {
  CampaignPlan stored = file_.plan;
  stored.devices.simulation.speed = stored_speed_;
  return campaignPlanToJson(stored).dump(2);
}

void CampaignSession::open(const std::string& db_path) {
  // The units' buses before anything is created: a refused plan leaves no database behind.
  checkUnitBuses(file_.plan, file_.dir, force_simulated_);
  db::Store store = db::Store::open(db_path);
  std::unique_ptr<DeviceSession> devices =
      openDeviceSession(file_.plan, params_, file_.dir, force_simulated_, device_options_);
  open(std::move(store), std::move(devices));
}

void CampaignSession::open(db::Store store, std::unique_ptr<DeviceSession> devices) {
  store_.emplace(std::move(store));
  devices_ = std::make_unique<WatchedDevices>(*this, std::move(devices));
}

RunSummary CampaignSession::run(RunOptions options) {
  if (!store_ || !devices_) throw std::logic_error("CampaignSession::run before open");
  options.abort = &abort_;
  options.abort_signal = &abort_signal_;
  options.pause = &pause_;
  options.plan_json = storedPlanJson();
  options.unit_parameters = unit_params_;
  return runCampaign(file_.plan, params_, *store_, *devices_, options);
}

StoredReport CampaignSession::report(const RunSummary& summary) const {
  return loadStoredReport(*store_, summary.campaign_id);
}

void CampaignSession::setTrialTurntable(hal::Turntable* table) {
  std::lock_guard<std::mutex> lock(table_mutex_);
  table_ = table;
}

bool CampaignSession::emergencyStop() {
  std::lock_guard<std::mutex> lock(table_mutex_);
  if (table_ == nullptr) {
    // Between trials (or in recovery): no table to stop, so make sure no further trial starts one.
    abort_.store(true);
    return false;
  }
  // The trial sees the latched e-stop and the runner pauses the campaign with "emergency stop"
  // (resumable once cleared); an abort here would hide that reason behind "aborted".
  try {
    table_->emergencyStop();
  } catch (const std::exception&) {
    // The runner sees the broken link on its next call and fails the trial; nothing to add here.
  }
  return true;
}

}  // namespace nf::bench
