#include "nf/ui/imu_monitor.h"

#include <exception>
#include <optional>

#include "nf/bench/device_factory.h"
#include "nf/bench/imu_clock.h"
#include "nf/bench/operator_message.h"
#include "nf/core/units.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;
/// Lets close() end the loop promptly even where the transport cannot be interrupted.
constexpr double kReadTimeoutS = 0.2;
/// The simulated IMU's world runs at wall time, like the lab's IMU.
constexpr double kSimulatedSpeed = 1.0;
constexpr std::uint64_t kSimulatedSeed = 1;
}  // namespace

ImuMonitor::ImuMonitor(QObject* parent) : QObject(parent) {}

ImuMonitor::~ImuMonitor() {
  close();
}

int ImuMonitor::open(const bench::ImuConfig& config, const std::shared_ptr<const hal::can::ImuProfile>& profile,
                     const hal::sim::SimTimingConfig& sim_timing) {
  close();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    snapshot_ = ImuSnapshot{};
  }
  running_.store(true);
  const int session = ++session_;
  reader_ =
      std::thread([this, config, profile, sim_timing, session] { readLoop(config, profile, sim_timing, session); });
  return session;
}

void ImuMonitor::readLoop(const bench::ImuConfig& config, const std::shared_ptr<const hal::can::ImuProfile>& profile,
                          const hal::sim::SimTimingConfig& sim_timing, int session) {
  QString identity;
  std::unique_ptr<bench::SimulatedRig> rig;
  std::unique_ptr<bench::ImuLink> link;
  bench::ImuLink* imu = nullptr;
  try {
    const double rate_hz = profile ? bench::describeImuProfile(*profile).sample_rate_hz : config.sample_rate_hz;
    if (config.kind == bench::ImuKind::kSimulated) {
      // Its own world at wall speed, real CAN frames over a socketpair; no table to serve.
      bench::SimulatedRigConfig c;
      c.seed = kSimulatedSeed;
      c.speed = kSimulatedSpeed;
      c.sample_rate_hz = rate_hz;
      c.serve_turntable = false;
      c.imu_profile = profile;
      c.timing = sim_timing;
      rig = std::make_unique<bench::SimulatedRig>(c);
      imu = &rig->imu();
      identity = "simulated IMU (CAN frames over a socketpair)";
    } else {
      bench::ImuConfig c = config;
      c.sample_rate_hz = rate_hz;
      switch (c.kind) {
        case bench::ImuKind::kSocketCan:
          identity = QString::fromStdString("SocketCAN " + c.interface);
          break;
        case bench::ImuKind::kSlcan:
          identity = QString::fromStdString("SLCAN " + c.port);
          break;
        case bench::ImuKind::kCandump:
          identity = QString::fromStdString("candump replay " + c.file);
          break;
        case bench::ImuKind::kSimulated:
          break;  // the rig above
      }
      bench::ImuNames names;
      names.profile = "IMU profile";
      names.source = "IMU source " + std::string(bench::imuKindName(c.kind));
      link = bench::openImu(c, "", names, profile);
      imu = link.get();
    }
    if (profile) identity += QString::fromStdString(", profile \"" + bench::describeImuProfile(*profile).name + "\"");
  } catch (const std::exception& ex) {
    const bench::OperatorMessage m = bench::explainDeviceError(ex, {bench::DeviceRole::kImu, "connect"});
    const QString sentence = QString::fromStdString(m.sentence);
    const QString detail = QString::fromStdString(m.detail);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      snapshot_.error = sentence;
      snapshot_.error_detail = detail;
    }
    emit openFailed(session, sentence, detail);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    snapshot_.open = true;
    snapshot_.identity = identity;
    rig_ = std::move(rig);
    link_ = std::move(link);
    reading_ = imu;
  }
  emit opened(session, identity);
  bench::ImuClockEstimator clock(imu->sampleRate());
  while (running_.load()) {
    est::ImuSample sample;
    try {
      const hal::ReadStatus status = imu->read(sample, kReadTimeoutS);
      std::lock_guard<std::mutex> lock(mutex_);
      snapshot_.integrity = imu->integrity();
      if (status == hal::ReadStatus::kEndOfStream) {
        snapshot_.ended = true;
        break;
      }
      if (status == hal::ReadStatus::kSample && sample.dt > 0) {
        if (const std::optional<std::string> resync = clock.add(sample.seq, sample.host_t)) {
          snapshot_.clock_resync = QString::fromStdString(*resync);
        }
        if (clock.ready() && clock.spanS() > 0.0) snapshot_.clock_ppm = clock.rateError() * 1e6;
        snapshot_.clock_resyncs = clock.resyncs();
        snapshot_.t_s = sample.t;
        for (int i = 0; i < 3; ++i) {
          snapshot_.gyro_deg_s[i] = sample.dtheta[i] / sample.dt * kDegPerRad;
          snapshot_.acc_m_s2[i] = sample.dv[i] / sample.dt;
        }
      }
    } catch (const std::exception& ex) {
      const bench::OperatorMessage m = bench::explainDeviceError(ex, {bench::DeviceRole::kImu, "read"});
      std::lock_guard<std::mutex> lock(mutex_);
      snapshot_.error = QString::fromStdString(m.sentence);
      snapshot_.error_detail = QString::fromStdString(m.detail);
      break;
    }
  }
}

void ImuMonitor::close() {
  running_.store(false);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (reading_ != nullptr) reading_->interrupt();
  }
  if (reader_.joinable()) reader_.join();
  std::unique_ptr<bench::SimulatedRig> rig;
  std::unique_ptr<bench::ImuLink> link;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    reading_ = nullptr;
    rig = std::move(rig_);
    link = std::move(link_);
    snapshot_.open = false;
  }
  // Destroyed outside the lock: the rig joins its emulator thread.
}

ImuSnapshot ImuMonitor::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return snapshot_;
}

}  // namespace nf::ui
