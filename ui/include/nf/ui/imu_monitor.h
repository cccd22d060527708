#pragma once
// The hardware panel's IMU monitor: opens an IMU through the bench's device factory (the
// simulated rig's IMU at wall speed, SocketCAN, SLCAN or a candump replay) and reads it on a
// thread of its own; the GUI reads a snapshot. No device call, not even the open, is made on the
// GUI thread.
#include <QObject>
#include <QString>

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "nf/bench/campaign_plan.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/sim_timing.h"

namespace nf::hal::can {
struct ImuProfile;
}  // namespace nf::hal::can

namespace nf::bench {
class ImuLink;
class SimulatedRig;
}  // namespace nf::bench

namespace nf::ui {

/// What the IMU monitor saw so far (copied under its lock by the GUI's timer).
struct ImuSnapshot {
  bool open = false;
  bool ended = false;    ///< end of stream (a replayed log is done)
  QString error;         ///< last transport error in operator words, one line
  QString error_detail;  ///< the driver's text of it
  QString identity;
  hal::ImuIntegrity integrity;
  double t_s = 0.0;
  double gyro_deg_s[3] = {0, 0, 0};
  double acc_m_s2[3] = {0, 0, 0};
  /// The IMU clock's rate error against the host's [ppm] (bench::ImuClockEstimator); NaN until
  /// two samples with host times have come (a replayed log older than a minute has none).
  double clock_ppm = std::numeric_limits<double>::quiet_NaN();
  std::uint64_t clock_resyncs = 0;
  QString clock_resync;  ///< the last resync's message
};

/// Opens and reads the IMU on its own thread (every ImuSource call happens there) and keeps a
/// snapshot; reports the open's outcome by signal.
class ImuMonitor : public QObject {
  Q_OBJECT

 public:
  explicit ImuMonitor(QObject* parent = nullptr);
  ~ImuMonitor() override;
  /// Starts the reader thread, which opens the transport and reads; returns at once. The outcome
  /// comes as opened() or openFailed(), with the number open() returned.
  /// `config` as a plan gives the IMU (the campaign opens its own from the plan); `profile` is its
  /// protocol as an IMU profile (docs/imu-profiles.md), loaded and checked by the panel, or null:
  /// the native protocol. Its rate replaces config.sample_rate_hz; the simulated IMU speaks it too.
  /// `sim_timing`: the simulated IMU's lab timing (its oscillator's ppm, receive jitter).
  int open(const bench::ImuConfig& config, const std::shared_ptr<const hal::can::ImuProfile>& profile,
           const hal::sim::SimTimingConfig& sim_timing = {});
  /// The number of the latest open(): a queued outcome of an earlier one is stale.
  int session() const { return session_; }
  /// Stops the reader (waking a blocked read) and closes the devices; waits for at most the read
  /// in flight, 0.2 s.
  void close();
  /// True between open() and close(), also after a failed open (close() clears it).
  bool isActive() const { return reader_.joinable(); }
  ImuSnapshot snapshot() const;

 signals:
  void opened(int session, const QString& identity);
  /// `sentence` in operator words, `detail` the driver's text.
  void openFailed(int session, const QString& sentence, const QString& detail);

 private:
  void readLoop(const bench::ImuConfig& config, const std::shared_ptr<const hal::can::ImuProfile>& profile,
                const hal::sim::SimTimingConfig& sim_timing, int session);

  int session_ = 0;  // GUI thread only
  std::atomic<bool> running_{false};
  std::thread reader_;
  mutable std::mutex mutex_;  // guards snapshot_ and the pointers below
  ImuSnapshot snapshot_;
  std::unique_ptr<bench::SimulatedRig> rig_;
  std::unique_ptr<bench::ImuLink> link_;
  bench::ImuLink* reading_ = nullptr;  // what close() interrupts
};

}  // namespace nf::ui
