#include "nf/ui/imu_monitor.h"

#include <exception>

#include "nf/bench/device_factory.h"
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
/// The panel has no bit-rate field; it opens an SLCAN adapter at the driver's default rate.
constexpr int kSlcanBitrate = 500000;

std::string imuKindName(ImuEndpoint::Kind kind) {
  switch (kind) {
    case ImuEndpoint::Kind::kSimulated:
      return "simulated";
    case ImuEndpoint::Kind::kSocketCan:
      return "socketcan";
    case ImuEndpoint::Kind::kSlcan:
      return "slcan";
    case ImuEndpoint::Kind::kCandump:
      return "candump";
  }
  return "?";
}
}  // namespace

ImuMonitor::ImuMonitor(QObject* parent) : QObject(parent) {}

ImuMonitor::~ImuMonitor() {
  close();
}

int ImuMonitor::open(const ImuEndpoint& endpoint) {
  close();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    snapshot_ = ImuSnapshot{};
  }
  running_.store(true);
  const int session = ++session_;
  reader_ = std::thread([this, endpoint, session] { readLoop(endpoint, session); });
  return session;
}

void ImuMonitor::readLoop(const ImuEndpoint& e, int session) {
  QString identity;
  std::unique_ptr<bench::SimulatedRig> rig;
  std::unique_ptr<bench::ImuLink> link;
  bench::ImuLink* imu = nullptr;
  try {
    if (e.kind == ImuEndpoint::Kind::kSimulated) {
      // Its own world at wall speed, real CAN frames over a socketpair; no table to serve.
      bench::SimulatedRigConfig c;
      c.seed = kSimulatedSeed;
      c.speed = kSimulatedSpeed;
      c.sample_rate_hz = e.sample_rate_hz;
      c.serve_turntable = false;
      c.imu_profile = e.profile;
      if (e.profile) c.sample_rate_hz = bench::describeImuProfile(*e.profile).sample_rate_hz;
      rig = std::make_unique<bench::SimulatedRig>(c);
      imu = &rig->imu();
      identity = "simulated IMU (CAN frames over a socketpair)";
    } else {
      bench::ImuConfig c;
      c.sample_rate_hz = e.profile ? bench::describeImuProfile(*e.profile).sample_rate_hz : e.sample_rate_hz;
      switch (e.kind) {
        case ImuEndpoint::Kind::kSocketCan:
          c.kind = bench::ImuKind::kSocketCan;
          c.interface = e.interface;
          identity = QString::fromStdString("SocketCAN " + e.interface);
          break;
        case ImuEndpoint::Kind::kSlcan:
          c.kind = bench::ImuKind::kSlcan;
          c.port = e.port;
          c.bitrate = kSlcanBitrate;
          identity = QString::fromStdString("SLCAN " + e.port);
          break;
        case ImuEndpoint::Kind::kCandump:
          c.kind = bench::ImuKind::kCandump;
          c.file = e.file;
          identity = QString::fromStdString("candump replay " + e.file);
          break;
        case ImuEndpoint::Kind::kSimulated:
          break;  // the rig above
      }
      bench::ImuNames names;
      names.profile = "IMU profile";
      names.source = "IMU source " + imuKindName(e.kind);
      link = bench::openImu(c, "", names, e.profile);
      imu = link.get();
    }
    if (e.profile)
      identity += QString::fromStdString(", profile \"" + bench::describeImuProfile(*e.profile).name + "\"");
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
