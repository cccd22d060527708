#include "nf/bench/stop_cause.h"

#include <csignal>
#include <stdexcept>
#include <utility>

namespace nf::bench {

const char* toString(FailureKind kind) {
  return nameOf(kFailureKindNames, kind).data();
}

StopCause stopCause(FailureKind kind, DeviceRole device, std::string detail, std::string action) {
  StopCause c;
  c.kind = kind;
  c.device = device;
  c.detail = std::move(detail);
  c.action = std::move(action);
  return c;
}

StopCause stopCause(FailureKind kind, DeviceRole device, const std::exception& error, std::string detail) {
  StopCause c = stopCause(kind, device, std::move(detail));
  if (const auto* hal_error = dynamic_cast<const hal::HalError*>(&error)) {
    c.hal_error = hal_error->kind();
    c.modbus_exception = hal_error->exceptionCode();
    c.fault = static_cast<hal::TurntableFault>(hal_error->faultCode());
    if (hal_error->whileConnecting()) c.action = "connect";
  }
  return c;
}

std::string signalName(int signal_number) {
  switch (signal_number) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    case SIGHUP:
      return "SIGHUP";
    default:
      return "signal " + std::to_string(signal_number);
  }
}

StopCause abortCause(int signal_number) {
  if (signal_number == 0) return stopCause(FailureKind::kAborted, DeviceRole::kOperator, "aborted by the operator");
  const std::string name = signalName(signal_number);
  return stopCause(FailureKind::kAborted, DeviceRole::kNone, "aborted by " + name + " sent to the program", name);
}

namespace {

template <typename E, std::size_t N>
E parsed(const EnumNames<E, N>& names, const std::string& text, const char* column) {
  const std::optional<E> value = fromName(names, text);
  if (!value) {
    throw std::runtime_error(std::string("stored stop cause: ") + column + " '" + text +
                             "' is not one of: " + nameList(names));
  }
  return *value;
}

}  // namespace

db::StoredStopCause toStored(const StopCause& c) {
  db::StoredStopCause s;
  s.kind = std::string(nameOf(kFailureKindNames, c.kind));
  s.device = std::string(nameOf(kDeviceRoleNames, c.device));
  s.hal_error = c.hal_error ? std::string(nameOf(hal::kHalErrorKindNames, *c.hal_error)) : std::string();
  s.modbus_exception = c.modbus_exception;
  s.fault_code = static_cast<int>(c.fault);
  s.action = c.action;
  s.unrecovered = c.unrecovered;
  s.detail = c.detail;
  return s;
}

StopCause fromStored(const db::StoredStopCause& s) {
  StopCause c;
  c.kind = parsed(kFailureKindNames, s.kind, "stop_kind");
  c.device = parsed(kDeviceRoleNames, s.device, "stop_device");
  if (!s.hal_error.empty()) c.hal_error = parsed(hal::kHalErrorKindNames, s.hal_error, "stop_hal_error");
  if (s.modbus_exception < 0 || s.modbus_exception > 255) {
    throw std::runtime_error("stored stop cause: stop_modbus_exception " + std::to_string(s.modbus_exception) +
                             " is not in [0, 255]");
  }
  c.modbus_exception = static_cast<std::uint8_t>(s.modbus_exception);
  c.fault = static_cast<hal::TurntableFault>(s.fault_code);
  c.action = s.action;
  c.unrecovered = s.unrecovered;
  c.detail = s.detail;
  return c;
}

}  // namespace nf::bench
