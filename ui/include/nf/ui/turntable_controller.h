#pragma once
// The hardware panel's turntable: a QObject on its own QThread that opens the table through the
// bench's device factory (a Modbus driver, or the simulated rig's table paced at wall time) and
// makes every device call there, never on the GUI thread.
#include <QObject>
#include <QString>

#include <memory>
#include <mutex>
#include <optional>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/turntable_lock.h"
#include "nf/hal/sim_timing.h"
#include "nf/hal/turntable.h"

class QTimer;

namespace nf::ui {

/// A status poll, in the panel's units.
struct TableStatusInfo {
  double angle_deg = 0.0;
  double rate_deg_s = 0.0;
  quint16 flags = 0;
  QString fault;
  QString flag_names;  ///< "ready moving estop"
  QString alarm;       ///< the latched e-stop or fault in operator words, empty when none
};

/// A device error for the panel: the operator's sentence, the driver's text, and what makes it
/// stale (docs/desktop-app.md "Hardware messages").
struct DeviceMessage {
  enum class Clears {
    kOnOperatorAction,  ///< a refused command: stays until the operator connects or commands again
    kWhenPollSucceeds,  ///< the link's trouble: gone once a status poll answers again
    kWhenAlarmClears,   ///< a refusal for a latched fault or e-stop: gone once the table reports it cleared
  };
  QString sentence;
  QString detail;
  Clears clears = Clears::kOnOperatorAction;
};

/// Owns the turntable (in simulation, the whole rig behind it) on its own QThread: every device
/// call happens there, never on the GUI thread.
class TurntableController : public QObject {
  Q_OBJECT

 public:
  explicit TurntableController(QObject* parent = nullptr);
  ~TurntableController() override;
  /// Any thread, never waits for a blocked poll (the driver's e-stop has its own channel).
  /// Returns false when nothing is connected.
  bool emergencyStop();

 public slots:
  /// The plan's turntable config: kSimulated is an in-process simulated table (its url unused),
  /// kModbus the table at `url`; `profile` is the register map either way. A kModbus table is
  /// held with its ownership lock in the bench's database `lock_db` while connected (the lock a
  /// campaign takes: docs/bench.md "Ownership"); a table another process drives is refused, the
  /// message naming the holder. An empty `lock_db` (no database) takes no lock.
  void connectTable(const nf::bench::TurntableConfig& config, const QString& lock_db = QString());
  void disconnectTable();
  void moveTo(double angle_deg);
  void runAtRate(double rate_deg_s);
  void stop();
  void clearFault();
  void poll();
  /// Times `count` status polls back to back (bench::measureRoundTrips, on this thread, so the
  /// regular poll waits meanwhile) and reports them with latencyMeasured; a failure is error().
  void measureLatency(int count);
  /// The lab timing the simulated table gets at its next connect (the plan's
  /// devices.simulation.timing): its round trips are then held on the wall, as `nfbench
  /// sim-turntable --plan` holds them.
  void setSimulatedTiming(const nf::hal::sim::SimTimingConfig& timing);
  /// Off while a campaign runs: its table may be this one, and a second Modbus master polling it
  /// would interleave with the trial's requests; commands (Stop) still poll once after.
  void setPolling(bool enabled);

 signals:
  void connectionChanged(bool connected, const QString& identity);
  void status(const nf::ui::TableStatusInfo& info);
  void error(const nf::ui::DeviceMessage& message);
  /// The round trips measureLatency timed [s].
  void latencyMeasured(double median_s, double p99_s, double jitter_s, int spikes, int polls);

 private:
  template <typename F>
  void command(const char* what, F&& f);
  void teardown();

  std::mutex table_mutex_;  // guards the pointer for emergencyStop from other threads
  // A simulated table keeps its rig alive through this pointer (aliasing), so an e-stop still in
  // flight on another thread never outlives the server it talks to.
  std::shared_ptr<hal::Turntable> table_;
  std::optional<bench::JogLock> jog_lock_;  // held while connected to a table on the bus
  QTimer* poll_timer_ = nullptr;
  bool polling_ = true;
  hal::sim::SimTimingConfig sim_timing_;
};

/// "ready moving estop" for the status bits, "-" for none.
QString flagNames(quint16 flags);

}  // namespace nf::ui

Q_DECLARE_METATYPE(nf::ui::TableStatusInfo)
Q_DECLARE_METATYPE(nf::ui::DeviceMessage)
