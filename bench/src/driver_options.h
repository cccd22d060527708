#pragma once
// Private to bench/src: the Modbus turntable driver's link policy for each use of the table, one
// policy whether the factory opens the driver (openTurntable) or the simulated rig does.
#include "nf/bench/campaign_plan.h"
#include "nf/bench/device_factory.h"
#include "nf/hal/modbus/modbus_turntable.h"

namespace nf::bench::factory_detail {

hal::modbus::ModbusTurntableOptions driverOptions(const TurntableConfig& t, TurntableUse use);

}  // namespace nf::bench::factory_detail
