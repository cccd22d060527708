#pragma once
// The turntable as the bench sees it (docs/architecture.md "Hardware abstraction"). Angles and rates in
// SI (rad, rad/s) here; the register map's degrees live in the Modbus profile.
//
// Threading contract: every method may block on device I/O (up to the driver's timeout, or its
// reconnect backoff). Call them from a worker thread, never from a UI thread. Methods are not
// re-entrant except emergencyStop(), which any thread may call at any time, concurrently with a
// blocked call on the worker thread: it must always reach the device.
#include <cstdint>
#include <optional>
#include <string>

namespace nf::hal {

/// Status bits of input register `status` (docs/turntable-modbus.md, default map).
namespace status_bit {
inline constexpr std::uint16_t kReady = 1u << 0;
inline constexpr std::uint16_t kMoving = 1u << 1;
inline constexpr std::uint16_t kInPosition = 1u << 2;
inline constexpr std::uint16_t kAtRate = 1u << 3;
inline constexpr std::uint16_t kFault = 1u << 4;
inline constexpr std::uint16_t kEstop = 1u << 5;
inline constexpr std::uint16_t kHomed = 1u << 6;
}  // namespace status_bit

/// Input register `fault_code` (docs/turntable-modbus.md).
enum class TurntableFault : std::uint16_t {
  kNone = 0,
  kWatchdog = 1,
  kFollowingError = 2,
  kEmergencyStop = 3,
  kDriveFault = 4,
  kLimit = 5,
};
const char* toString(TurntableFault fault);

/// Holding register `command` values (docs/turntable-modbus.md).
enum class TurntableCommand : std::uint16_t {
  kNone = 0,
  kMove = 1,
  kRun = 2,
  kStop = 3,
  kEmergencyStop = 4,
  kClearFault = 5,
  kHome = 6,
};

/// The table's position latched at the IMU's sync pulse: the controller latches its encoder on
/// every pulse of the IMU's sync output and counts the pulses, so `sync_counter` equals the IMU
/// sample counter (mod 2^32) and the bench can put the table angle on IMU time exactly, which
/// polling cannot (a 10 ms poll latency at 10 deg/s is 0.1 deg of heading). Optional in a profile.
struct SyncLatch {
  double position = 0.0;           ///< [rad], [0, 2π)
  std::uint32_t sync_counter = 0;  ///< IMU sample counter of the pulse
};

struct TurntableStatus {
  double position = 0.0;    ///< measured angle [rad], [0, 2π)
  double rate = 0.0;        ///< measured rate [rad/s]
  std::uint16_t flags = 0;  ///< status_bit::*
  TurntableFault fault = TurntableFault::kNone;
  std::uint32_t encoder_counts = 0;
  std::uint16_t command_ack = 0;
  std::optional<SyncLatch> latch;  ///< when the profile maps the latch registers

  bool has(std::uint16_t bit) const { return (flags & bit) != 0; }
};

class Turntable {
 public:
  virtual ~Turntable() = default;
  Turntable() = default;
  Turntable(const Turntable&) = delete;
  Turntable& operator=(const Turntable&) = delete;

  virtual void connect() = 0;
  /// Sends stop first when connected (a table left spinning is a hazard), then closes.
  virtual void disconnect() = 0;
  virtual bool isConnected() const = 0;

  /// Move to an absolute angle in [0, 2π) (the shorter way round).
  virtual void moveTo(double angle_rad) = 0;
  /// Run at a signed rate until stopped.
  virtual void runAtRate(double rate_rad_s) = 0;
  /// Decelerate to rest at the acceleration limit.
  virtual void stop() = 0;
  /// Latches in the device until clearFault(). Safe to call from any thread.
  virtual void emergencyStop() = 0;
  virtual void clearFault() = 0;
  /// Move to 0 and set the homed flag on arrival.
  virtual void home() = 0;
  virtual void setAccelLimit(double accel_rad_s2) = 0;

  virtual TurntableStatus status() = 0;

  /// While enabled the driver writes the watchdog counter from its own thread at the profile's
  /// period; a trial enables it for its duration.
  virtual void setHeartbeat(bool enabled) = 0;

  /// How often the link to the device was found broken and re-established since connect(): a trial
  /// that sees it change cannot vouch for the table's motion meanwhile (its watchdog may have
  /// stopped it), so it fails. Safe from any thread.
  virtual std::uint64_t linkLosses() const { return 0; }

  /// Human-readable identity for provenance ("modbus tcp://127.0.0.1:1502 unit 1 profile default").
  virtual std::string identity() const = 0;
};

}  // namespace nf::hal
