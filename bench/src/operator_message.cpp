#include "nf/bench/operator_message.h"

#include <array>
#include <cstdlib>
#include <utility>

#include <fmt/format.h>

#include "nf/hal/modbus/modbus_error.h"

namespace nf::bench {

namespace {

namespace ec = hal::modbus::exception_code;
using hal::HalErrorKind;
using hal::TurntableFault;

std::string what(const DeviceAction& where) {
  return where.action.empty() ? std::string("the command") : "the " + where.action;
}

bool isConnect(const DeviceAction& where) {
  return where.action == "connect";
}

// The operator's words for each Modbus exception code (MODBUS Application Protocol Specification
// V1.1b3, §7, says what each means for the server); {code, sentence with {} for the action}.
struct ExceptionText {
  std::uint8_t code;
  const char* text;
};
constexpr std::array<ExceptionText, 9> kExceptionTexts = {{
    {ec::kIllegalFunction, "the turntable controller does not support {}: check the register-map profile"},
    {ec::kIllegalDataAddress, "the turntable controller has no register for {}: check the register-map profile"},
    {ec::kIllegalDataValue, "the turntable refused {}: the value is outside what the controller accepts"},
    {ec::kServerDeviceFailure, "the drive refused {}: the controller reports a device failure"},
    {ec::kAcknowledge, "the turntable is still working on an earlier command: try {} again shortly"},
    {ec::kServerDeviceBusy, "the turntable is busy and refused {}: try again shortly"},
    {ec::kMemoryParityError, "the turntable controller reports a memory error: it needs servicing"},
    {ec::kGatewayPathUnavailable, "the Modbus gateway has no path to the turntable controller: check the gateway"},
    {ec::kGatewayTargetFailed,
     "the turntable controller did not answer through the Modbus gateway: check that it is on and its unit id"},
}};

// fmt leaves a pattern without {} as it is: those sentences do not name the action.
std::string format(const char* pattern, const std::string& action) {
  return fmt::format(fmt::runtime(pattern), action);
}

std::string turntableSentence(HalErrorKind kind, const DeviceAction& where, unsigned code, TurntableFault fault) {
  const std::string action = what(where);
  switch (kind) {
    case HalErrorKind::kConfig:
      return "the turntable settings cannot be used: fix the address or the register-map profile";
    case HalErrorKind::kConnection:
      if (isConnect(where))
        return "cannot reach the turntable controller: check that it is on, the cable and the address";
      return "the link to the turntable was lost during " + action + ": check the cable and the controller";
    case HalErrorKind::kTimeout:
      return "the turntable controller did not answer " + action +
             " in time: check the cable, the address and that "
             "it is on";
    case HalErrorKind::kDeviceException:
      for (const ExceptionText& t : kExceptionTexts) {
        if (t.code == code) return format(t.text, action);
      }
      return "the turntable refused " + action;
    case HalErrorKind::kProtocol:
      return "the turntable's answer to " + action + " was garbled: check the cable, the baud rate and the unit id";
    case HalErrorKind::kDeviceFault:
      return "the turntable refused " + action + ": " + faultSentence(fault) + "; clear the fault first";
    case HalErrorKind::kSystem:
      return "the computer could not talk to the turntable: an operating-system call failed";
  }
  return "the turntable reported an error";
}

std::string imuSentence(HalErrorKind kind, const DeviceAction& where) {
  switch (kind) {
    case HalErrorKind::kConfig:
      return "the IMU settings cannot be used: fix the source, the address or the profile";
    case HalErrorKind::kConnection:
      if (isConnect(where)) return "cannot reach the IMU: check the CAN adapter, the cable and the address";
      return "the IMU link closed: the CAN adapter or the other end went away";
    case HalErrorKind::kTimeout:
      return "the IMU stopped sending data: check its power and the CAN cable";
    case HalErrorKind::kDeviceException:
      return "the CAN adapter refused a command: check its bit rate and that no other program uses it";
    case HalErrorKind::kProtocol:
      return "the IMU's data could not be read: malformed frames or log lines";
    case HalErrorKind::kDeviceFault:
      return "the IMU reports a fault";
    case HalErrorKind::kSystem:
      return "the computer could not use the IMU's CAN interface or log file: an operating-system call failed";
  }
  return "the IMU reported an error";
}

const char* genericSentence(DeviceRole device) {
  switch (device) {
    case DeviceRole::kTurntable:
      return "the turntable reported an error";
    case DeviceRole::kImu:
      return "the IMU reported an error";
    case DeviceRole::kStore:
      return "the database reported an error";
    case DeviceRole::kNone:
    case DeviceRole::kOperator:
      break;
  }
  return "the bench reported an error";
}

OperatorMessage said(std::string sentence, std::string detail) {
  OperatorMessage m;
  m.sentence = std::move(sentence);
  m.detail = std::move(detail);
  return m;
}

std::string count(std::uint64_t n, const char* what) {
  return std::to_string(n) + " " + what;
}

}  // namespace

std::string OperatorMessage::oneLine() const {
  return detail.empty() ? sentence : sentence + " (" + detail + ")";
}

std::string faultSentence(TurntableFault fault) {
  switch (fault) {
    case TurntableFault::kNone:
      return "it reports a fault";
    case TurntableFault::kWatchdog:
      return "its watchdog stopped it (the bench's heartbeat stopped)";
    case TurntableFault::kFollowingError:
      return "the drive could not follow the commanded motion";
    case TurntableFault::kEmergencyStop:
      return "the emergency stop is latched";
    case TurntableFault::kDriveFault:
      return "the drive is faulted";
    case TurntableFault::kLimit:
      return "it ran into a limit";
  }
  return "it reports an unknown fault";
}

std::string alarmSentence(const hal::TurntableStatus& s) {
  if (s.has(hal::status_bit::kEstop) || s.fault == TurntableFault::kEmergencyStop) {
    return "the emergency stop is latched: clear the fault to move again";
  }
  if (s.has(hal::status_bit::kFault) || s.fault != TurntableFault::kNone) {
    return "the turntable is faulted: " + faultSentence(s.fault) + "; clear the fault to move again";
  }
  return {};
}

OperatorMessage explainDeviceError(HalErrorKind kind, const std::string& detail, const DeviceAction& where,
                                   unsigned modbus_exception_code, TurntableFault latched_fault) {
  OperatorMessage m;
  switch (where.device) {
    case DeviceRole::kTurntable:
      m.sentence = turntableSentence(kind, where, modbus_exception_code, latched_fault);
      break;
    case DeviceRole::kImu:
      m.sentence = imuSentence(kind, where);
      break;
    case DeviceRole::kNone:
    case DeviceRole::kStore:
    case DeviceRole::kOperator:
      m.sentence = genericSentence(where.device);
      break;
  }
  m.detail = detail;
  m.kind = kind;
  return m;
}

OperatorMessage explainDeviceError(const std::exception& error, const DeviceAction& where) {
  if (const auto* hal_error = dynamic_cast<const hal::HalError*>(&error)) {
    return explainDeviceError(hal_error->kind(), hal_error->what(), where, hal_error->exceptionCode(),
                              static_cast<TurntableFault>(hal_error->faultCode()));
  }
  return said(genericSentence(where.device), error.what());
}

std::vector<OperatorMessage> explainImuIntegrity(const hal::ImuIntegrity& before, const hal::ImuIntegrity& now) {
  // {counter, sentence, unit of its count}: each a way the link loses or corrupts samples.
  struct Counter {
    std::uint64_t hal::ImuIntegrity::*field;
    const char* sentence;
    const char* unit;
  };
  static constexpr std::array<Counter, 9> kCounters = {{
      {&hal::ImuIntegrity::error_frames,
       "the CAN bus reports errors (error frames, such as bus-off): check the cable, its termination and the bit "
       "rate",
       "CAN error frame(s)"},
      {&hal::ImuIntegrity::crc_errors, "the IMU's frames fail their CRC check: check the CAN cable and its termination",
       "CRC error(s)"},
      {&hal::ImuIntegrity::dropped_samples, "the IMU's samples have gaps in their counter: samples are being lost",
       "sample(s) missing"},
      {&hal::ImuIntegrity::rolling_counter_errors,
       "the IMU's frames arrive with a wrong rolling counter: frames are being lost or repeated",
       "rolling-counter error(s)"},
      {&hal::ImuIntegrity::incomplete_samples, "some IMU samples arrived incomplete: frames are being lost",
       "incomplete sample(s)"},
      {&hal::ImuIntegrity::bad_lines, "the CAN adapter delivers malformed input: check the adapter and its port",
       "malformed line(s) or record(s)"},
      {&hal::ImuIntegrity::bad_values,
       "some IMU samples decoded to values that are not numbers (NaN or infinite) and were dropped: check the IMU "
       "profile's scales against the IMU's data sheet",
       "bad sample(s)"},
      {&hal::ImuIntegrity::mixed_samples,
       "the IMU's frames of one sample carried different sample counters: frames are being lost, and the samples "
       "they would have mixed were dropped",
       "mixed sample(s)"},
      {&hal::ImuIntegrity::counter_wrap_suspects,
       "the IMU's sample counter may have wrapped in a gap: more samples than counted may be missing, and the time "
       "stamps after the gap may be early by whole counter periods",
       "gap(s) the counter cannot measure"},
  }};
  std::vector<OperatorMessage> out;
  for (const Counter& c : kCounters) {
    const std::uint64_t was = before.*(c.field);
    const std::uint64_t is = now.*(c.field);
    if (is > was) out.push_back(said(c.sentence, count(is - was, c.unit) + " (" + std::to_string(is) + " in all)"));
  }
  if (now.resyncs > before.resyncs) {
    // The receiver started its numbering over (docs/can-imu-protocol.md §7.1): the samples across
    // that moment are gone, and the missing ones the receiver could count are said with it.
    std::string detail =
        count(now.resyncs - before.resyncs, "resynchronisation(s)") + " (" + std::to_string(now.resyncs) + " in all)";
    if (now.dropped_samples > before.dropped_samples) {
      detail += ", " + count(now.dropped_samples - before.dropped_samples, "sample(s) missing") + " meanwhile";
    }
    out.push_back(
        said("the IMU's sample numbering had to be re-established: the IMU restarted or the CAN bus was off, "
             "so samples are missing at that moment; check the IMU's power and the CAN cable",
             detail));
  }
  return out;
}

namespace {

// The sentence of the device condition a cause names, without the detail.
std::string causeSentence(const StopCause& c, bool simulated_table) {
  // A device error: the HAL's kind decides, as on the Hardware tab.
  const auto device_error = [&c](DeviceRole device) {
    if (!c.hal_error) return std::string(genericSentence(device));
    return explainDeviceError(*c.hal_error, c.detail, {device, c.action}, c.modbus_exception, c.fault).sentence;
  };
  switch (c.kind) {
    case FailureKind::kNone:
    case FailureKind::kTrialsPending:
    case FailureKind::kRefused:
      // The bench's own words already.
      return c.detail;
    case FailureKind::kGate:
      return "the trial failed its check '" + c.action + "'";
    case FailureKind::kSamplesLost:
      return "the IMU lost more samples than the plan allows (gaps in its sample counter): check the CAN cable";
    case FailureKind::kTurntable:
      return device_error(DeviceRole::kTurntable);
    case FailureKind::kTurntableLinkLost:
      return "the link to the turntable dropped during the trial, so its motion cannot be vouched for";
    case FailureKind::kMotionTimeout:
      return "the turntable did not finish its motion in time";
    case FailureKind::kTurntableFault:
      return "the turntable stopped the trial: " + faultSentence(c.fault) +
             "; clear the fault, then the campaign goes on";
    case FailureKind::kEmergencyStop:
      // What clears it depends on the table: a simulated one is made anew by the next run, a real
      // one keeps its latch until the operator clears it through a connection of their own (the
      // Hardware tab shows "not connected" after a campaign's e-stop, so it must say to connect).
      if (simulated_table) {
        return "the emergency stop is latched and the table is stopped: Start resumes the campaign (its simulated "
               "table starts without the fault)";
      }
      return "the emergency stop is latched and the table is stopped: on the Hardware tab connect the table, press "
             "Clear fault and disconnect, then Start resumes the campaign";
    case FailureKind::kImuSilent:
      return imuSentence(HalErrorKind::kTimeout, {DeviceRole::kImu, "read"});
    case FailureKind::kImu:
      return device_error(DeviceRole::kImu);
    case FailureKind::kImuEnded:
      return "the IMU data ended: the replayed log ran out or the bus closed";
    case FailureKind::kAborted:
      // A signal is not the operator: an auditor reads a logout's SIGHUP as such (abortCause).
      if (!c.action.empty()) return "aborted by " + c.action + " sent to the program; the campaign stays resumable";
      return "aborted by the operator";
    case FailureKind::kInternal:
      return "the bench hit an internal error";
    case FailureKind::kRecordUnusable:
      return "the stored raw record cannot be reprocessed this way";
    case FailureKind::kDevicesUnavailable:
      return c.hal_error ? device_error(c.device) : "the devices could not be made ready for the trial";
  }
  return c.detail;
}

// The kinds whose detail is the bench's own sentence already: shown alone.
bool isOwnWords(FailureKind kind) {
  switch (kind) {
    case FailureKind::kNone:
    case FailureKind::kTrialsPending:
    case FailureKind::kRefused:
    case FailureKind::kAborted:
      return true;
    default:
      return false;
  }
}

}  // namespace

OperatorMessage explainStopCause(const StopCause& cause, bool simulated_table) {
  if (isOwnWords(cause.kind) && !cause.unrecovered) return said(causeSentence(cause, simulated_table), {});
  std::string sentence = causeSentence(cause, simulated_table);
  if (cause.unrecovered) sentence = "the devices did not recover: " + sentence;
  return said(std::move(sentence), cause.detail);
}

}  // namespace nf::bench
