#include "nf/ui/bench_worker.h"

#include <QMetaType>

#include <cmath>
#include <exception>

#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/core/units.h"
#include "nf/database/store.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;

int registerTypes() {
  qRegisterMetaType<CampaignJob>("nf::ui::CampaignJob");
  qRegisterMetaType<ProgressInfo>("nf::ui::ProgressInfo");
  qRegisterMetaType<TrialDoneInfo>("nf::ui::TrialDoneInfo");
  qRegisterMetaType<std::shared_ptr<const bench::StoredReport>>("std::shared_ptr<const nf::bench::StoredReport>");
  return 0;
}

ProgressInfo toInfo(const bench::RunProgress& p) {
  ProgressInfo info;
  info.position = p.position;
  info.total = p.total;
  info.finished = p.finished;
  info.index = p.spec.index;
  info.attempt = p.attempt;
  info.azimuth_deg = p.spec.azimuth_deg;
  info.algorithm = QString::fromStdString(std::string(est::algorithmName(p.spec.algorithm)));
  info.phase = QString::fromStdString(p.phase);
  info.trial_fraction = p.trial_fraction;
  info.eta_s = p.eta_s;
  return info;
}
}  // namespace

// Forwards to the real session and publishes the trial's turntable to emergencyStop() for exactly
// the time the session guarantees it exists (beginTrial .. endTrial): the simulated session makes a
// fresh world and table per attempt, so a pointer kept longer would dangle.
//
// It also keeps what the trial read from its devices (the table's status at each of the trial's
// polls) for the Hardware tab, so the tab shows the campaign's table without a second Modbus master
// polling it: all on the worker thread, where the trial and the progress callback run.
class BenchWorker::GuardedSession final : public bench::DeviceSession {
 public:
  GuardedSession(BenchWorker& owner, std::unique_ptr<bench::DeviceSession> inner)
      : owner_(owner), inner_(std::move(inner)), recorder_(*this) {}
  ~GuardedSession() override { owner_.setCurrentTurntable(nullptr); }

  void beginTrial(const bench::TrialSpec& spec, int attempt) override {
    owner_.setCurrentTurntable(nullptr);
    in_trial_ = false;
    inner_->beginTrial(spec, attempt);
    owner_.setCurrentTurntable(&inner_->turntable());
    in_trial_ = true;
    devices_.known = true;
    devices_.has_table_status = false;
    devices_.table_identity = QString::fromStdString(inner_->turntable().identity());
    devices_.imu_identity = QString::fromStdString(inner_->imu().identity());
    devices_.imu_rate_hz = inner_->imu().sampleRate();
  }
  void endTrial() override {
    owner_.setCurrentTurntable(nullptr);
    if (in_trial_) devices_.imu_integrity = inner_->imu().integrity();  // the trial's devices still exist
    in_trial_ = false;
    inner_->endTrial();
  }
  bool recover(std::string& why) override {
    owner_.setCurrentTurntable(nullptr);
    const bool ok = inner_->recover(why);
    if (ok) owner_.setCurrentTurntable(&inner_->turntable());
    return ok;
  }
  hal::Turntable& turntable() override { return recorder_; }
  hal::ImuSource& imu() override { return inner_->imu(); }
  std::optional<double> truthTableHeading() const override { return inner_->truthTableHeading(); }
  std::vector<db::DeviceIdentity> identities() const override { return inner_->identities(); }
  std::optional<db::BusLog> takeBusLog() override { return inner_->takeBusLog(); }
  std::vector<std::string> exclusiveResources() const override { return inner_->exclusiveResources(); }
  std::optional<std::string> replayedLog() const override { return inner_->replayedLog(); }

  /// Worker thread (the progress callback): the devices as the trial last saw them.
  CampaignDevices devices() {
    CampaignDevices d = devices_;
    d.in_trial = in_trial_;
    // The counters are the source's own copy (ImuSource::integrity: any thread), not a device request.
    if (in_trial_) d.imu_integrity = inner_->imu().integrity();
    return d;
  }
  void setRun(bool simulated, double speed) {
    devices_.simulated = simulated;
    devices_.speed = speed;
  }

 private:
  // The trial's turntable: every call goes to the session's, and each status the trial reads is kept.
  class RecordingTurntable final : public hal::Turntable {
   public:
    explicit RecordingTurntable(GuardedSession& s) : s_(s) {}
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
      s_.devices_.table = st;
      s_.devices_.has_table_status = true;
      return st;
    }
    void setHeartbeat(bool enabled) override { t().setHeartbeat(enabled); }
    std::uint64_t linkLosses() const override { return s_.inner_->turntable().linkLosses(); }
    std::string identity() const override { return s_.inner_->turntable().identity(); }

   private:
    hal::Turntable& t() { return s_.inner_->turntable(); }
    GuardedSession& s_;
  };

  BenchWorker& owner_;
  std::unique_ptr<bench::DeviceSession> inner_;
  RecordingTurntable recorder_;
  bool in_trial_ = false;
  CampaignDevices devices_;
};

BenchWorker::BenchWorker(QObject* parent) : QObject(parent) {
  static const int registered = registerTypes();
  (void)registered;
}

BenchWorker::~BenchWorker() = default;

void BenchWorker::setCurrentTurntable(hal::Turntable* table) {
  std::lock_guard<std::mutex> lock(table_mutex_);
  current_table_ = table;
}

bool BenchWorker::emergencyStop() {
  std::lock_guard<std::mutex> lock(table_mutex_);
  if (current_table_ == nullptr) {
    // Between trials (or in recovery): no table to stop, so make sure no further trial starts one.
    if (running_.load()) abort_.store(true);
    return false;
  }
  // The trial sees the latched e-stop and the runner pauses the campaign with "emergency stop"
  // (resumable once cleared); an abort here would hide that reason behind "aborted".

  try {
    current_table_->emergencyStop();
  } catch (const std::exception&) {
    // The runner sees the broken link on its next call and fails the trial; nothing to add here.
  }
  return true;
}

LiveBatch BenchWorker::takeLive() {
  std::lock_guard<std::mutex> lock(live_mutex_);
  LiveBatch out;
  out.trial_label = live_.trial_label;
  out.phase = live_.phase;
  out.trial_index = live_.trial_index;
  out.algorithm = live_.algorithm;
  out.samples_seen = live_.samples_seen;
  out.samples_kept = live_.samples_kept;
  std::swap(out.t_s, live_.t_s);
  std::swap(out.gyro_x, live_.gyro_x);
  std::swap(out.gyro_y, live_.gyro_y);
  std::swap(out.gyro_z, live_.gyro_z);
  std::swap(out.acc_x, live_.acc_x);
  std::swap(out.acc_y, live_.acc_y);
  std::swap(out.acc_z, live_.acc_z);
  std::swap(out.table_deg, live_.table_deg);
  std::swap(out.est_t_s, live_.est_t_s);
  std::swap(out.est_heading_deg, live_.est_heading_deg);
  std::swap(out.est_sigma_deg, live_.est_sigma_deg);
  return out;
}

void BenchWorker::addLive(const bench::RunProgress& p, const bench::LiveSample& s, bool keep_all) {
  std::lock_guard<std::mutex> lock(live_mutex_);
  ++live_.samples_seen;
  if (p.spec.index != live_.trial_index) {
    // A new trial: the display starts over, so points of the old one still buffered go.
    LiveBatch fresh;
    fresh.trial_index = p.spec.index;
    fresh.algorithm = p.spec.algorithm;
    fresh.samples_seen = live_.samples_seen;
    fresh.samples_kept = live_.samples_kept;
    live_ = std::move(fresh);
    live_.trial_label = QString("trial %1 of %2: %3 at %4 deg (attempt %5)")
                            .arg(p.position)
                            .arg(p.total)
                            .arg(QString::fromStdString(std::string(est::algorithmName(p.spec.algorithm))))
                            .arg(p.spec.azimuth_deg, 0, 'f', 1)
                            .arg(p.attempt);
    live_counter_ = 0;
  }
  live_.phase = QString::fromLatin1(s.phase);
  // Estimates are kept at every decimation step as well; at speed 1 nothing is dropped.
  if (!keep_all && (live_counter_++ % kMaxSpeedDecimation) != 0) return;
  ++live_.samples_kept;
  live_.t_s.push_back(s.t_s);
  live_.gyro_x.push_back(s.gyro_rate.x() * kDegPerRad);
  live_.gyro_y.push_back(s.gyro_rate.y() * kDegPerRad);
  live_.gyro_z.push_back(s.gyro_rate.z() * kDegPerRad);
  live_.acc_x.push_back(s.specific_force.x());
  live_.acc_y.push_back(s.specific_force.y());
  live_.acc_z.push_back(s.specific_force.z());
  live_.table_deg.push_back(s.table_angle * kDegPerRad);
  if (s.has_estimate) {
    double heading = std::fmod(s.table_heading * kDegPerRad, 360.0);
    if (heading < 0) heading += 360.0;
    live_.est_t_s.push_back(s.t_s);
    live_.est_heading_deg.push_back(heading);
    live_.est_sigma_deg.push_back(s.heading_sigma * kDegPerRad);
  }
  if (!keep_all && live_.t_s.size() > kMaxSpeedBufferedPoints) {
    // The GUI has not drained for a while (busy): keep the newest half.
    const std::size_t drop = live_.t_s.size() / 2;
    for (auto* v : {&live_.t_s, &live_.gyro_x, &live_.gyro_y, &live_.gyro_z, &live_.acc_x, &live_.acc_y, &live_.acc_z,
                    &live_.table_deg}) {
      v->erase(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(drop));
    }
  }
}

void BenchWorker::run(const CampaignJob& job) {
  abort_.store(false);
  running_.store(true);
  {
    std::lock_guard<std::mutex> lock(live_mutex_);
    live_ = LiveBatch{};
  }
  try {
    const est::Parameters params = bench::planParameters(job.plan, job.plan_dir);
    db::Store store = db::Store::open(job.db_path);
    GuardedSession session(*this, bench::openDeviceSession(job.plan, params, job.plan_dir, job.force_simulated));
    // Real devices run at wall speed (100 Hz): every sample is displayed; so is a paced simulation.
    const bool simulated = bench::runsSimulated(job.plan, job.force_simulated);
    const bool keep_all = !simulated || job.plan.devices.simulation.speed > 0.0;
    session.setRun(simulated, job.plan.devices.simulation.speed);
    bench::RunOptions options;
    options.resume = job.resume;
    options.campaign_id = job.campaign_id;
    options.plan_dir = job.plan_dir;
    options.plan_json = job.plan_json.empty() ? bench::campaignPlanToJson(job.plan).dump(2) : job.plan_json;
#ifdef NF_GIT_DESCRIBE
    options.nfbench_version = NF_GIT_DESCRIBE;
#else
    options.nfbench_version = "nfbench-gui";
#endif
    options.abort = &abort_;
    options.pause = &pause_;
    bench::RunProgress last;
    options.progress = [&](const bench::RunProgress& p) {
      last = p;
      ProgressInfo info = toInfo(p);
      info.devices = session.devices();
      emit progress(info);
    };
    options.log = [&](const std::string& line) { emit logLine(QString::fromStdString(line)); };
    options.event = [&](const db::EventRecord& e) {
      emit eventStored(QString::fromStdString(e.time_utc), QString::fromStdString(e.kind),
                       QString::fromStdString(e.message));
    };
    options.live = [&](const bench::RunProgress& p, const bench::LiveSample& s) { addLive(p, s, keep_all); };
    options.trial_done = [&](db::RowId trial_id, const bench::TrialResult& r) {
      TrialDoneInfo info;
      info.index = last.spec.index;
      info.trial_id = trial_id;
      info.status = QString::fromLatin1(bench::toString(r.status));
      info.has_error = r.heading_error.has_value();
      if (r.heading_error) info.heading_error_deg = *r.heading_error * kDegPerRad;
      info.heading_sigma_deg = r.heading_sigma * kDegPerRad;
      info.reason = QString::fromStdString(r.reason);
      info.integrity = r.integrity;
      emit trialDone(info);
    };
    emit started(static_cast<qint64>(bench::planTrials(job.plan).size()));
    const bench::RunSummary summary = bench::runCampaign(job.plan, store, session, options);
    auto report = std::make_shared<const bench::StoredReport>(bench::loadStoredReport(store, summary.campaign_id));
    running_.store(false);
    emit finished(summary.campaign_id, summary.completed, QString::fromStdString(summary.stop_reason), report);
  } catch (const std::exception& e) {
    running_.store(false);
    emit failed(QString::fromStdString(e.what()));
  }
}

}  // namespace nf::ui
