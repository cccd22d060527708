#include "nf/ui/turntable_controller.h"

#include <QMetaType>
#include <QStringList>
#include <QTimer>

#include <cmath>
#include <exception>
#include <utility>

#include "nf/bench/device_factory.h"
#include "nf/bench/operator_message.h"
#include "nf/bench/poll_latency.h"
#include "nf/core/units.h"
#include "nf/hal/device_url.h"
#include "nf/hal/ignored_errors.h"

namespace nf::ui {

namespace {
using nf::units::kDegPerRad;
/// Status poll period: fast enough to watch a move, slow enough to leave the bus to a campaign.
constexpr int kPollPeriodMs = 200;
/// The simulated table's world runs at wall time, so the jog controls behave like the lab's table.
constexpr double kSimulatedSpeed = 1.0;
constexpr std::uint64_t kSimulatedSeed = 1;

DeviceMessage toMessage(const std::exception& e, const std::string& action) {
  const bench::OperatorMessage m = bench::explainDeviceError(e, {bench::DeviceRole::kTurntable, action});
  DeviceMessage out;
  out.sentence = QString::fromStdString(m.sentence);
  out.detail = QString::fromStdString(m.detail);
  if (m.kind == hal::HalErrorKind::kDeviceFault) {
    out.clears = DeviceMessage::Clears::kWhenAlarmClears;
  } else if (action == "status read") {
    out.clears = DeviceMessage::Clears::kWhenPollSucceeds;
  }
  return out;
}

int registerTypes() {
  qRegisterMetaType<TableStatusInfo>("nf::ui::TableStatusInfo");
  qRegisterMetaType<DeviceMessage>("nf::ui::DeviceMessage");
  return 0;
}
}  // namespace

QString flagNames(quint16 flags) {
  namespace b = hal::status_bit;
  QStringList names;
  const std::pair<std::uint16_t, const char*> bits[] = {
      {b::kReady, "ready"},    {b::kMoving, "moving"}, {b::kInPosition, "in-position"},
      {b::kAtRate, "at-rate"}, {b::kFault, "fault"},   {b::kEstop, "estop"},
      {b::kHomed, "homed"}};
  for (const auto& [bit, name] : bits) {
    if ((flags & bit) != 0) names << name;
  }
  return names.isEmpty() ? QStringLiteral("-") : names.join(' ');
}

TurntableController::TurntableController(QObject* parent) : QObject(parent) {
  static const int registered = registerTypes();
  (void)registered;
}

TurntableController::~TurntableController() {
  teardown();
}

bool TurntableController::emergencyStop() {
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table = table_;
  }
  if (!table) return false;
  try {
    table->emergencyStop();
  } catch (const std::exception& e) {
    emit error(toMessage(e, "emergency stop"));
  }
  return true;
}

void TurntableController::teardown() {
  if (poll_timer_ != nullptr) poll_timer_->stop();
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table.swap(table_);
  }
  if (table) {
    try {
      table->disconnect();  // sends stop first: a table left spinning is a hazard
    } catch (const std::exception& e) {
      // The panel is closing the table; its watchdog stops it if the stop could not be sent.
      hal::noteIgnoredError("hardware panel: turntable disconnect", e.what());
    }
  }
  // The last owner tears down the driver (and a simulated rig: server, pacer, world, in order).
  table.reset();
  jog_lock_.reset();  // after the stop: a campaign may take the table from here on
}

void TurntableController::connectTable(const bench::TurntableConfig& config, const QString& lock_db) {
  teardown();
  if (config.kind == bench::TurntableKind::kModbus && !lock_db.isEmpty()) {
    try {
      jog_lock_.emplace(lock_db.toStdString(), config);
    } catch (const std::exception& e) {
      // Not a device error: the table may be fine, and busy. Nothing was sent to it.
      emit connectionChanged(false, QString());
      DeviceMessage m;
      m.sentence = QString::fromStdString(e.what());
      emit error(m);
      return;
    }
  }
  try {
    std::shared_ptr<hal::Turntable> table;
    if (config.kind == bench::TurntableKind::kSimulated) {
      // As `nfbench sim-turntable` does: the world's clock paced to wall time by the rig's pacer,
      // served over Modbus TCP on loopback, so the panel holds a real conversation.
      bench::SimulatedRigConfig rig;
      rig.seed = kSimulatedSeed;
      rig.speed = kSimulatedSpeed;
      rig.register_profile = bench::loadRegisterProfile(config, bench::TurntableUse::kPanel);
      rig.driver = bench::TurntableUse::kPanel;
      rig.imu = false;
      rig.timing = sim_timing_;
      auto simulated = std::make_shared<bench::SimulatedRig>(rig);  // connects the driver
      table = std::shared_ptr<hal::Turntable>(simulated, &simulated->turntable());
    } else {
      table = bench::openTurntable(config, bench::TurntableUse::kPanel);
      table->connect();
    }
    {
      std::lock_guard<std::mutex> lock(table_mutex_);
      table_ = table;
    }
    if (poll_timer_ == nullptr) {
      poll_timer_ = new QTimer(this);
      connect(poll_timer_, &QTimer::timeout, this, &TurntableController::poll);
    }
    if (polling_) poll_timer_->start(kPollPeriodMs);
    QString identity = QString::fromStdString(table->identity());
    if (config.kind == bench::TurntableKind::kSimulated) identity = "simulated table, " + identity;
    emit connectionChanged(true, identity);
    poll();
  } catch (const std::exception& e) {
    teardown();
    emit connectionChanged(false, QString());
    emit error(toMessage(e, "connect"));
  }
}

void TurntableController::disconnectTable() {
  teardown();
  emit connectionChanged(false, QString());
}

template <typename F>
void TurntableController::command(const char* what, F&& f) {
  std::shared_ptr<hal::Turntable> table;
  {
    std::lock_guard<std::mutex> lock(table_mutex_);
    table = table_;
  }
  if (!table) {
    DeviceMessage m;
    m.sentence = QString("the turntable is not connected: connect it before the %1").arg(what);
    emit error(m);
    return;
  }
  try {
    f(*table);
  } catch (const std::exception& e) {
    emit error(toMessage(e, what));
  }
}

void TurntableController::moveTo(double angle_deg) {
  command("move",
          [&](hal::Turntable& t) { t.moveTo(std::fmod(std::fmod(angle_deg, 360.0) + 360.0, 360.0) / kDegPerRad); });
  poll();
}
void TurntableController::runAtRate(double rate_deg_s) {
  command("run", [&](hal::Turntable& t) { t.runAtRate(rate_deg_s / kDegPerRad); });
  poll();
}
void TurntableController::stop() {
  command("stop", [](hal::Turntable& t) { t.stop(); });
  poll();
}
void TurntableController::clearFault() {
  command("clear fault", [](hal::Turntable& t) { t.clearFault(); });
  poll();
}

void TurntableController::measureLatency(int count) {
  command("status read", [&](hal::Turntable& t) {
    const bench::RoundTripSummary r = bench::summarizeRoundTrips(bench::measureRoundTrips(t, count, 0.0));
    emit latencyMeasured(r.median_s, r.p99_s, r.jitter_s, static_cast<int>(r.spikes), static_cast<int>(r.polls));
  });
}

void TurntableController::setSimulatedTiming(const hal::sim::SimTimingConfig& timing) {
  sim_timing_ = timing;
}

void TurntableController::setPolling(bool enabled) {
  polling_ = enabled;
  if (poll_timer_ == nullptr) return;
  const bool connected = [this] {
    std::lock_guard<std::mutex> lock(table_mutex_);
    return table_ != nullptr;
  }();
  if (enabled && connected) {
    poll_timer_->start(kPollPeriodMs);
    poll();
  } else {
    poll_timer_->stop();
  }
}

void TurntableController::poll() {
  command("status read", [&](hal::Turntable& t) {
    const hal::TurntableStatus s = t.status();
    TableStatusInfo info;
    info.angle_deg = s.position * kDegPerRad;
    info.rate_deg_s = s.rate * kDegPerRad;
    info.flags = s.flags;
    info.fault = QString::fromLatin1(hal::toString(s.fault));
    info.flag_names = flagNames(s.flags);
    info.alarm = QString::fromStdString(bench::alarmSentence(s));
    emit status(info);
  });
}

}  // namespace nf::ui
