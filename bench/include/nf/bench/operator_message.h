#pragma once
// Hardware messages in operator words (docs/desktop-app.md "Hardware messages"): the one
// translation from the HAL's errors (HalErrorKind, the Modbus exception codes and the latched
// turntable fault of a ModbusError), the turntable's status bits and the IMU's integrity counters to
// a sentence an operator acts on, with the driver's own text kept as the detail. The Hardware tab,
// the Campaign tab's stop message and `nfbench turntable` / `nfbench imu` all use it.
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/stop_cause.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/imu_source.h"
#include "nf/hal/turntable.h"

namespace nf::bench {

struct OperatorMessage {
  /// What happened and, where the operator can act, what to do; no register address, exception
  /// code or errno text.
  std::string sentence;
  /// The original message (the driver's text), empty when the sentence is all there is.
  std::string detail;
  /// The HAL's kind of the error it translates, when it came from one: a display decides from it
  /// when the message is stale (a refusal for a latched fault clears with the fault).
  std::optional<hal::HalErrorKind> kind;
  /// "sentence (detail)", or the sentence alone: the CLI's and the event log's one line.
  std::string oneLine() const;
};

/// What the operator or the trial asked for, as the sentence names it ("the move"). `action` is a
/// noun: "move", "run", "stop", "clear fault", "emergency stop", "home", "status read", "connect"
/// (the open: a connection error then says the device cannot be reached, not that it was lost),
/// "read"; empty: "the command".
struct DeviceAction {
  DeviceRole device = DeviceRole::kTurntable;  ///< kTurntable or kImu; another role: a generic sentence
  std::string action;
};

/// A device error: a hal::HalError (a ModbusError adds its exception code and latched fault) in
/// operator words, what() as the detail. Any other exception: the device's generic sentence.
OperatorMessage explainDeviceError(const std::exception& error, const DeviceAction& where);

/// The same translation from its parts, for an error known only by kind and text.
OperatorMessage explainDeviceError(hal::HalErrorKind kind, const std::string& detail, const DeviceAction& where,
                                   unsigned modbus_exception_code = 0,
                                   hal::TurntableFault latched_fault = hal::TurntableFault::kNone);

/// "the drive is faulted", "the emergency stop is latched", ...; every TurntableFault has one.
std::string faultSentence(hal::TurntableFault fault);

/// The latched alarm a status shows (e-stop or fault bit, or a fault code), with what to do;
/// empty when there is none.
std::string alarmSentence(const hal::TurntableStatus& status);

/// The IMU link's trouble between two integrity snapshots of one stream (CRC failures, gaps in the
/// sample counter, CAN error frames such as bus-off, rolling-counter errors, malformed input, a
/// resynchronised numbering after an IMU restart or a bus-off): one message per counter that grew,
/// its counts as the detail; empty when none grew.
std::vector<OperatorMessage> explainImuIntegrity(const hal::ImuIntegrity& before, const hal::ImuIntegrity& now);

/// A trial's failure or a campaign's stop in operator words, one switch on the cause's kind (and,
/// for a device error, on the HAL's kind, exception code and fault), with the bench's one line as
/// the detail. A cause that is already the bench's own words ("aborted by the operator") is the
/// sentence, with no detail. `simulated_table`: the campaign ran on a simulated table, which the
/// next run makes anew (an e-stop needs no clearing there).
OperatorMessage explainStopCause(const StopCause& cause, bool simulated_table = false);

}  // namespace nf::bench
