#pragma once
// The ModbusError a call throws, for tests that check its kind, function and exception code; a
// call that throws none fails the test.
#include <gtest/gtest.h>

#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/modbus_error.h"

namespace nf::hal::modbus::testing {

template <typename Fn>
ModbusError modbusError(Fn&& fn) {
  try {
    fn();
  } catch (const ModbusError& e) {
    return e;
  }
  ADD_FAILURE() << "no ModbusError";
  return ModbusError(HalErrorKind::kSystem, "none", 0, "", 0, 0);
}

}  // namespace nf::hal::modbus::testing
