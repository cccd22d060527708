#include "nf/ui/bench_worker.h"

#include <QMetaType>

#include <algorithm>
#include <cmath>
#include <exception>

#include "nf/bench/build_info.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/campaign_session.h"
#include "nf/core/units.h"
#include "nf/database/store.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;

int registerTypes() {
  qRegisterMetaType<CampaignJob>("nf::ui::CampaignJob");
  qRegisterMetaType<ProgressInfo>("nf::ui::ProgressInfo");
  qRegisterMetaType<TrialDoneInfo>("nf::ui::TrialDoneInfo");
  qRegisterMetaType<bench::StopCause>("nf::bench::StopCause");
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
  info.state = p.state;
  info.phase = QString::fromStdString(p.phase);
  info.trial_fraction = p.trial_fraction;
  info.eta_s = p.eta_s;
  info.units = p.units;
  return info;
}

// The campaign's devices as its running trial last saw them, for the Hardware tab: kept from the
// trial's own calls (the table's status at each of its polls), so the tab shows the campaign's
// table without a second Modbus master polling it. All on the worker thread, where the trial and
// the progress callback run.
class CampaignDeviceView final : public bench::DeviceObserver {
 public:
  CampaignDeviceView(bool simulated, double speed) {
    devices_.simulated = simulated;
    devices_.speed = speed;
  }
  void trialStarted(const hal::Turntable& table, const hal::ImuSource& imu) override {
    imu_ = &imu;
    devices_.known = true;
    devices_.has_table_status = false;
    devices_.table_identity = QString::fromStdString(table.identity());
    devices_.imu_identity = QString::fromStdString(imu.identity());
    devices_.imu_rate_hz = imu.sampleRate();
  }
  void tableRead(const hal::TurntableStatus& status) override {
    devices_.table = status;
    devices_.has_table_status = true;
  }
  void trialEnding(const hal::ImuSource& imu) override {
    devices_.imu_integrity = imu.integrity();
    imu_ = nullptr;
  }
  CampaignDevices devices() const {
    CampaignDevices d = devices_;
    d.in_trial = imu_ != nullptr;
    // The counters are the source's own copy (ImuSource::integrity: any thread), not a device request.
    if (imu_) d.imu_integrity = imu_->integrity();
    return d;
  }

 private:
  const hal::ImuSource* imu_ = nullptr;  ///< the running trial's, between trialStarted and trialEnding
  CampaignDevices devices_;
};
}  // namespace

// Makes the session reachable by the controls (pause, abort, e-stop) for the time run() uses it,
// with what they asked before it existed.
class BenchWorker::Running {
 public:
  Running(BenchWorker& worker, bench::CampaignSession& session) : worker_(worker) {
    std::lock_guard<std::mutex> lock(worker_.session_mutex_);
    if (worker_.pause_) session.pause();
    if (worker_.abort_) session.abort(worker_.abort_signal_);
    worker_.session_ = &session;
  }
  Running(const Running&) = delete;
  Running& operator=(const Running&) = delete;
  ~Running() { end(); }
  void end() {
    std::lock_guard<std::mutex> lock(worker_.session_mutex_);
    worker_.session_ = nullptr;
  }

 private:
  BenchWorker& worker_;
};

BenchWorker::BenchWorker(QObject* parent) : QObject(parent) {
  static const int registered = registerTypes();
  (void)registered;
}

BenchWorker::~BenchWorker() = default;

void BenchWorker::setPaused(bool paused) {
  std::lock_guard<std::mutex> lock(session_mutex_);
  pause_ = paused;
  if (session_ == nullptr) return;
  if (paused) {
    session_->pause();
  } else {
    session_->resume();
  }
}

void BenchWorker::requestAbort(int signal_number) {
  std::lock_guard<std::mutex> lock(session_mutex_);
  if (!abort_) abort_signal_ = signal_number;
  abort_ = true;
  if (session_) session_->abort(signal_number);
}

bool BenchWorker::emergencyStop() {
  std::lock_guard<std::mutex> lock(session_mutex_);
  if (session_) return session_->emergencyStop();
  // Starting (no session yet): make sure no trial starts.
  if (running_.load()) abort_ = true;
  return false;
}

std::vector<LiveBatch> BenchWorker::takeLive() {
  std::lock_guard<std::mutex> lock(live_mutex_);
  std::vector<LiveBatch> out(live_.size());
  for (std::size_t u = 0; u < live_.size(); ++u) {
    LiveBatch& from = live_[u];
    LiveBatch& to = out[u];
    to.trial_label = from.trial_label;
    to.phase = from.phase;
    to.trial_index = from.trial_index;
    to.algorithm = from.algorithm;
    to.samples_seen = from.samples_seen;
    to.samples_kept = from.samples_kept;
    std::swap(to.t_s, from.t_s);
    std::swap(to.gyro_x, from.gyro_x);
    std::swap(to.gyro_y, from.gyro_y);
    std::swap(to.gyro_z, from.gyro_z);
    std::swap(to.acc_x, from.acc_x);
    std::swap(to.acc_y, from.acc_y);
    std::swap(to.acc_z, from.acc_z);
    std::swap(to.table_deg, from.table_deg);
    std::swap(to.est_t_s, from.est_t_s);
    std::swap(to.est_heading_deg, from.est_heading_deg);
    std::swap(to.est_sigma_deg, from.est_sigma_deg);
  }
  return out;
}

void BenchWorker::addLive(const bench::RunProgress& p, const bench::LiveSample& s, bool keep_all) {
  std::lock_guard<std::mutex> lock(live_mutex_);
  // Each unit has its own buffer (the Live tab shows the unit the operator picked; every unit's
  // trial is kept so a switch shows the picked one's whole trial).
  const auto unit = static_cast<std::size_t>(std::max(0, s.unit));
  if (unit >= live_.size()) {
    live_.resize(unit + 1);
    live_counter_.resize(unit + 1, 0);
  }
  LiveBatch& live = live_[unit];
  ++live.samples_seen;
  if (p.spec.index != live.trial_index) {
    // A new trial: the display starts over, so points of the old one still buffered go.
    LiveBatch fresh;
    fresh.trial_index = p.spec.index;
    fresh.algorithm = p.spec.algorithm;
    fresh.samples_seen = live.samples_seen;
    fresh.samples_kept = live.samples_kept;
    live = std::move(fresh);
    live.trial_label = QString("trial %1 of %2: %3 at %4 deg (attempt %5)")
                           .arg(p.position)
                           .arg(p.total)
                           .arg(QString::fromStdString(std::string(est::algorithmName(p.spec.algorithm))))
                           .arg(p.spec.azimuth_deg, 0, 'f', 1)
                           .arg(p.attempt);
    live_counter_[unit] = 0;
  }
  live.phase = QString::fromLatin1(s.phase);
  // Estimates are kept at every decimation step as well; at speed 1 nothing is dropped.
  if (!keep_all && (live_counter_[unit]++ % kMaxSpeedDecimation) != 0) return;
  ++live.samples_kept;
  live.t_s.push_back(s.t_s);
  live.gyro_x.push_back(s.gyro_rate.x() * kDegPerRad);
  live.gyro_y.push_back(s.gyro_rate.y() * kDegPerRad);
  live.gyro_z.push_back(s.gyro_rate.z() * kDegPerRad);
  live.acc_x.push_back(s.specific_force.x());
  live.acc_y.push_back(s.specific_force.y());
  live.acc_z.push_back(s.specific_force.z());
  live.table_deg.push_back(s.table_angle * kDegPerRad);
  if (s.has_estimate) {
    double heading = std::fmod(s.table_heading * kDegPerRad, 360.0);
    if (heading < 0) heading += 360.0;
    live.est_t_s.push_back(s.t_s);
    live.est_heading_deg.push_back(heading);
    live.est_sigma_deg.push_back(s.heading_sigma * kDegPerRad);
  }
  if (!keep_all && live.t_s.size() > kMaxSpeedBufferedPoints) {
    // The GUI has not drained for a while (busy): keep the newest half.
    const std::size_t drop = live.t_s.size() / 2;
    for (auto* v : {&live.t_s, &live.gyro_x, &live.gyro_y, &live.gyro_z, &live.acc_x, &live.acc_y, &live.acc_z,
                    &live.table_deg}) {
      v->erase(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(drop));
    }
  }
}

void BenchWorker::run(const CampaignJob& job) {
  {
    std::lock_guard<std::mutex> lock(session_mutex_);
    abort_ = false;
    abort_signal_ = 0;
  }
  running_.store(true);
  {
    std::lock_guard<std::mutex> lock(live_mutex_);
    live_.assign(std::max<std::size_t>(1, bench::planUnits(job.plan.plan).size()), LiveBatch{});
    live_counter_.assign(live_.size(), 0);
  }
  try {
    bench::CampaignSession session(job.plan);
    Running running(*this, session);
    if (job.speed) session.setSimulationSpeed(*job.speed);
    session.setForceSimulated(job.force_simulated);
    session.open(job.db_path);
    // Real devices run at wall speed (100 Hz): every sample is displayed; so is a paced simulation.
    const double speed = session.plan().devices.simulation.speed;
    const bool keep_all = !session.simulated() || speed > 0.0;
    CampaignDeviceView view(session.simulated(), speed);
    session.setDeviceObserver(&view);
    bench::RunOptions options;
    options.resume = job.resume;
    options.campaign_id = job.campaign_id;
    options.nfbench_version = std::string(bench::version());
    bench::RunProgress last;
    options.progress = [&](const bench::RunProgress& p) {
      last = p;
      ProgressInfo info = toInfo(p);
      info.devices = view.devices();
      emit progress(info);
    };
    options.log = [&](const std::string& line) { emit logLine(QString::fromStdString(line)); };
    options.event = [&](const db::EventRecord& e) {
      emit eventStored(QString::fromStdString(e.time_utc), QString::fromStdString(e.kind),
                       QString::fromStdString(e.message), e.severity == db::EventSeverity::kAlarm, e.unit.value_or(-1));
    };
    options.live = [&](const bench::RunProgress& p, const bench::LiveSample& s) { addLive(p, s, keep_all); };
    options.trial_done = [&](db::RowId trial_id, const bench::TrialResult& r) {
      TrialDoneInfo info;
      info.index = last.spec.index;
      info.unit = r.unit;
      info.trial_id = trial_id;
      info.status = QString::fromLatin1(bench::toString(r.status));
      info.has_error = r.heading_error.has_value();
      if (r.heading_error) info.heading_error_deg = *r.heading_error * kDegPerRad;
      info.heading_sigma_deg = r.heading_sigma * kDegPerRad;
      info.reason = QString::fromStdString(r.cause.detail);
      info.cause = r.cause;
      info.integrity = r.integrity;
      emit trialDone(info);
    };
    emit started(static_cast<qint64>(bench::planTrials(session.plan()).size()));
    const bench::RunSummary summary = session.run(options);
    auto report = std::make_shared<const bench::StoredReport>(session.report(summary));
    running.end();
    running_.store(false);
    emit finished(summary.campaign_id, summary.completed, summary.stop, report);
  } catch (const std::exception& e) {
    running_.store(false);
    emit failed(bench::stopCause(bench::FailureKind::kRefused, bench::DeviceRole::kNone, e, e.what()));
  }
}

}  // namespace nf::ui
