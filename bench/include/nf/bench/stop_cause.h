#pragma once
// Why a trial or a campaign run stopped, as one value from the device that failed to the screen
// (docs/bench.md "Stop causes"): the trial procedure and the runner fill it where they catch the
// failure, the store keeps it as columns (docs/database.md "Stop causes"), the live events carry
// it, and the operator's sentence is a switch on it (operator_message.h, explainStopCause). The
// text the bench has always written (events, `last_error`, the CLI's exit line) is its detail, so
// nothing downstream has to read that text to learn what happened.
#include <cstdint>
#include <exception>
#include <optional>
#include <string>

#include "nf/core/enum_names.h"
#include "nf/database/records.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/turntable.h"

namespace nf::bench {

/// Who or what the cause belongs to.
enum class DeviceRole { kNone, kTurntable, kImu, kStore, kOperator };
inline constexpr EnumNames<DeviceRole, 5> kDeviceRoleNames = {{{DeviceRole::kNone, ""},
                                                               {DeviceRole::kTurntable, "turntable"},
                                                               {DeviceRole::kImu, "imu"},
                                                               {DeviceRole::kStore, "store"},
                                                               {DeviceRole::kOperator, "operator"}}};
static_assert(namesAreUnique(kDeviceRoleNames));

/// Why a trial did not finish or a run stopped, so the runner can decide (retry, suspend until the
/// device is back, pause for the operator) and the operator be told. The trial's kinds first, then
/// the runner's own.
enum class FailureKind {
  kNone,
  kGate,                ///< a pre-trial gate failed (`action` names it)
  kSamplesLost,         ///< the stream lost more samples than gates.max_missing_samples allows
  kTurntable,           ///< a turntable command or poll failed (a HAL error)
  kTurntableLinkLost,   ///< the table's link dropped and was re-established during the trial
  kMotionTimeout,       ///< a move, spin-up or flip did not end in time
  kTurntableFault,      ///< the table reports a fault (`fault`)
  kEmergencyStop,       ///< the table's emergency stop is latched
  kImuSilent,           ///< no sample within the IMU timeout
  kImu,                 ///< the IMU source failed (a HAL error)
  kImuEnded,            ///< the IMU stream ended (a replayed log ran out; a closed bus)
  kAborted,             ///< the operator aborted
  kInternal,            ///< anything else that escaped the procedure (a filter, a callback, the store)
  kRecordUnusable,      ///< reprocessing: the stored raw record cannot give this trial
  kDevicesUnavailable,  ///< the session could not make the devices ready for a trial
  kTrialsPending,       ///< the run ended with trials neither finished nor given up
  kRefused,             ///< the run was refused before its first trial (plan, store, lock)
};
inline constexpr EnumNames<FailureKind, 17> kFailureKindNames = {
    {{FailureKind::kNone, "none"},
     {FailureKind::kGate, "gate"},
     {FailureKind::kSamplesLost, "samples-lost"},
     {FailureKind::kTurntable, "turntable"},
     {FailureKind::kTurntableLinkLost, "turntable-link-lost"},
     {FailureKind::kMotionTimeout, "motion-timeout"},
     {FailureKind::kTurntableFault, "turntable-fault"},
     {FailureKind::kEmergencyStop, "emergency-stop"},
     {FailureKind::kImuSilent, "imu-silent"},
     {FailureKind::kImu, "imu"},
     {FailureKind::kImuEnded, "imu-ended"},
     {FailureKind::kAborted, "aborted"},
     {FailureKind::kInternal, "internal"},
     {FailureKind::kRecordUnusable, "record-unusable"},
     {FailureKind::kDevicesUnavailable, "devices-unavailable"},
     {FailureKind::kTrialsPending, "trials-pending"},
     {FailureKind::kRefused, "refused"}}};
static_assert(namesAreUnique(kFailureKindNames));
const char* toString(FailureKind kind);

struct StopCause {
  FailureKind kind = FailureKind::kNone;
  DeviceRole device = DeviceRole::kNone;
  /// The HAL's kind of the error behind it, when a device threw one.
  std::optional<hal::HalErrorKind> hal_error;
  std::uint8_t modbus_exception = 0;                       ///< with kDeviceException; 0 = none
  hal::TurntableFault fault = hal::TurntableFault::kNone;  ///< the fault the table reported
  /// What was asked when it failed, as the operator's sentence names it ("connect"; a gate's
  /// name); empty: not known.
  std::string action;
  /// The runner waited for the devices to recover from this cause and gave up (campaign paused).
  bool unrecovered = false;
  /// The bench's one line about it (the driver's text inside), as events and the store print it.
  std::string detail;

  bool operator==(const StopCause& o) const {
    return kind == o.kind && device == o.device && hal_error == o.hal_error && modbus_exception == o.modbus_exception &&
           fault == o.fault && action == o.action && unrecovered == o.unrecovered && detail == o.detail;
  }
  bool operator!=(const StopCause& o) const { return !(*this == o); }
};

/// A cause without a device error behind it.
StopCause stopCause(FailureKind kind, DeviceRole device, std::string detail, std::string action = {});

/// A cause from a caught exception: a hal::HalError gives its kind, exception code, reported fault
/// and whether it ended a connect; any other exception gives the kind and detail only.
StopCause stopCause(FailureKind kind, DeviceRole device, const std::exception& error, std::string detail);

/// "SIGINT", "SIGTERM", "SIGHUP", else "signal N": how the stored trail and the logs name a signal.
std::string signalName(int signal_number);

/// An abort's cause. signal_number 0: the operator (Abort, F12 between trials, a quit); else the
/// signal that stopped the program (a closed terminal's SIGHUP, a shutdown's SIGTERM, Ctrl-C), named
/// in `action` ("SIGHUP") so the stored trail says which, not "the operator" for a logout.
StopCause abortCause(int signal_number);

/// The cause as the store's columns keep it, and back. fromStored throws std::runtime_error naming
/// the column when a name is not one of this build's (a file written by a newer nfbench).
db::StoredStopCause toStored(const StopCause& cause);
StopCause fromStored(const db::StoredStopCause& stored);

}  // namespace nf::bench
