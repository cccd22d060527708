#include "nf/bench/operator_message.h"

#include <array>
#include <cstdlib>
#include <utility>

#include "nf/hal/modbus/modbus_error.h"

namespace nf::bench {

namespace {

namespace ec = hal::modbus::exception_code;
using hal::HalErrorKind;
using hal::TurntableFault;

bool contains(const std::string& text, const char* part) {
  return text.find(part) != std::string::npos;
}

bool startsWith(const std::string& text, const char* prefix) {
  return text.rfind(prefix, 0) == 0;
}

std::string what(const DeviceAction& where) {
  return where.action.empty() ? std::string("the command") : "the " + where.action;
}

bool isConnect(const DeviceAction& where) {
  return where.action == "connect";
}

// The operator's words for each Modbus exception code (MODBUS Application Protocol Specification
// V1.1b3, §7, says what each means for the server); {code, sentence with %s for the action}.
struct ExceptionText {
  std::uint8_t code;
  const char* text;
};
constexpr std::array<ExceptionText, 9> kExceptionTexts = {{
    {ec::kIllegalFunction, "the turntable controller does not support %s: check the register-map profile"},
    {ec::kIllegalDataAddress, "the turntable controller has no register for %s: check the register-map profile"},
    {ec::kIllegalDataValue, "the turntable refused %s: the value is outside what the controller accepts"},
    {ec::kServerDeviceFailure, "the drive refused %s: the controller reports a device failure"},
    {ec::kAcknowledge, "the turntable is still working on an earlier command: try %s again shortly"},
    {ec::kServerDeviceBusy, "the turntable is busy and refused %s: try again shortly"},
    {ec::kMemoryParityError, "the turntable controller reports a memory error: it needs servicing"},
    {ec::kGatewayPathUnavailable, "the Modbus gateway has no path to the turntable controller: check the gateway"},
    {ec::kGatewayTargetFailed,
     "the turntable controller did not answer through the Modbus gateway: check that it is on and its unit id"},
}};

std::string format(const char* pattern, const std::string& action) {
  std::string out(pattern);
  const auto at = out.find("%s");
  if (at != std::string::npos) out.replace(at, 2, action);
  return out;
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
  return device == DeviceRole::kTurntable ? "the turntable reported an error" : "the IMU reported an error";
}

// The HAL's message forms (hal/modbus/src/modbus_turntable.cpp, hal/can/src/*.cpp), for an error
// that reaches us only as text (a trial's reason): the kind its thrower gave it.
struct TextForm {
  const char* marker;
  HalErrorKind kind;
  const char* action;  // nullptr: the caller's
};
constexpr std::array<TextForm, 12> kTextForms = {{
    {"refused while fault '", HalErrorKind::kDeviceFault, nullptr},
    {"): exception ", HalErrorKind::kDeviceException, nullptr},
    {"no reply within", HalErrorKind::kTimeout, nullptr},
    {": bad reply", HalErrorKind::kProtocol, nullptr},
    {"registers in the reply", HalErrorKind::kProtocol, nullptr},
    {"end of stream inside a CAN record", HalErrorKind::kProtocol, nullptr},
    {"refused command '", HalErrorKind::kDeviceException, nullptr},
    {"not connected (call connect())", HalErrorKind::kConnection, "connect"},
    {" failed after ", HalErrorKind::kConnection, "connect"},
    {"peer closed", HalErrorKind::kConnection, nullptr},
    {": interrupted", HalErrorKind::kConnection, nullptr},
    {"poll on ", HalErrorKind::kSystem, nullptr},
}};

OperatorMessage said(std::string sentence, std::string detail) {
  OperatorMessage m;
  m.sentence = std::move(sentence);
  m.detail = std::move(detail);
  return m;
}

TurntableFault faultNamed(const std::string& name) {
  for (int f = 0; f <= static_cast<int>(TurntableFault::kLimit); ++f) {
    if (name == hal::toString(static_cast<TurntableFault>(f))) return static_cast<TurntableFault>(f);
  }
  return TurntableFault::kNone;
}

// The quoted name after `marker` ("... fault 'drive fault' is latched").
std::string quotedAfter(const std::string& text, const char* marker) {
  const auto at = text.find(marker);
  if (at == std::string::npos) return {};
  const auto begin = at + std::string(marker).size();
  const auto end = text.find('\'', begin);
  return end == std::string::npos ? std::string() : text.substr(begin, end - begin);
}

/// A HAL message known only as text, in operator words.
OperatorMessage explainHalText(const std::string& text, DeviceRole device) {
  for (const TextForm& form : kTextForms) {
    if (!contains(text, form.marker)) continue;
    DeviceAction where{device, form.action != nullptr ? form.action : ""};
    unsigned code = 0;
    if (form.kind == HalErrorKind::kDeviceException) {
      const auto at = text.find(form.marker);
      code = static_cast<unsigned>(std::strtoul(text.c_str() + at + std::string(form.marker).size(), nullptr, 10));
    }
    const TurntableFault fault =
        form.kind == HalErrorKind::kDeviceFault ? faultNamed(quotedAfter(text, "fault '")) : TurntableFault::kNone;
    return explainDeviceError(form.kind, text, where, code, fault);
  }
  return said(genericSentence(device), text);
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
  m.sentence = where.device == DeviceRole::kTurntable
                   ? turntableSentence(kind, where, modbus_exception_code, latched_fault)
                   : imuSentence(kind, where);
  m.detail = detail;
  m.kind = kind;
  return m;
}

OperatorMessage explainDeviceError(const std::exception& error, const DeviceAction& where) {
  if (const auto* modbus = dynamic_cast<const hal::modbus::ModbusError*>(&error)) {
    return explainDeviceError(modbus->kind(), modbus->what(), where, modbus->exceptionCode(), modbus->latchedFault());
  }
  if (const auto* hal_error = dynamic_cast<const hal::HalError*>(&error)) {
    return explainDeviceError(hal_error->kind(), hal_error->what(), where);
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

OperatorMessage explainRunReason(const std::string& reason) {
  // The runner's and the trial's reasons (bench/src/campaign_runner.cpp, trial_procedure.cpp).
  static constexpr std::string_view kNoRecover = "devices did not recover within ";
  if (startsWith(reason, kNoRecover.data())) {
    const auto colon = reason.find(": ", kNoRecover.size());
    const std::string why = colon == std::string::npos ? std::string() : reason.substr(colon + 2);
    return said("the devices did not recover: " + explainRunReason(why).sentence, reason);
  }
  if (startsWith(reason, "devices: ")) return said(explainRunReason(reason.substr(9)).sentence, reason);
  if (startsWith(reason, "emergency stop: ") || contains(reason, "turntable emergency stop is latched")) {
    return said(
        "the emergency stop is latched and the table is stopped: clear the fault on the Hardware tab, then Start "
        "resumes the campaign",
        reason);
  }
  if (startsWith(reason, "turntable fault: ")) {
    const std::string rest = reason.substr(17);
    return said("the turntable stopped the trial: " + faultSentence(faultNamed(rest.substr(0, rest.find(" (")))) +
                    "; clear the fault, then the campaign goes on",
                reason);
  }
  if (startsWith(reason, "IMU silent for ")) {
    return said(imuSentence(HalErrorKind::kTimeout, {DeviceRole::kImu, "read"}), reason);
  }
  if (startsWith(reason, "IMU stream ended") || (contains(reason, "the replayed log") && contains(reason, "ended"))) {
    return said("the IMU data ended: the replayed log ran out or the bus closed", reason);
  }
  if (startsWith(reason, "IMU: ")) return said(explainHalText(reason.substr(5), DeviceRole::kImu).sentence, reason);
  if (contains(reason, "samples lost from the IMU stream")) {
    return said("the IMU lost more samples than the plan allows (gaps in its sample counter): check the CAN cable",
                reason);
  }
  if (startsWith(reason, "gate ")) {
    const std::string name = reason.substr(5, reason.find(' ', 5) - 5);
    return said("the trial failed its check '" + name + "'", reason);
  }
  if (contains(reason, "turntable link lost and re-established")) {
    return said("the link to the turntable dropped during the trial, so its motion cannot be vouched for", reason);
  }
  if (startsWith(reason, "turntable did not reach") || contains(reason, "did not end within") ||
      contains(reason, "not in position")) {
    return said("the turntable did not finish its motion in time", reason);
  }
  if (startsWith(reason, "internal error")) return said("the bench hit an internal error", reason);
  if (startsWith(reason, "modbus") || contains(reason, "(addr ")) {
    return said(explainHalText(reason, DeviceRole::kTurntable).sentence, reason);
  }
  for (const TextForm& form : kTextForms) {
    if (contains(reason, form.marker)) return said(explainHalText(reason, DeviceRole::kTurntable).sentence, reason);
  }
  return said(reason, {});
}

}  // namespace nf::bench
