#pragma once
// What the simulated turntable server's files share (sim_turntable_server.cpp: transports and
// lifecycle; sim_turntable_requests.cpp: answering a request; sim_turntable_faults.cpp: injected
// faults, the watchdog and observation). Private to hal/modbus/src.
#include <modbus.h>

#include <chrono>

namespace nf::hal::modbus::sim_server {

constexpr int kTickUs = 10000;  // watchdog and scheduled-fault resolution (wall time)

inline modbus_t* mb(void* p) {
  return static_cast<modbus_t*>(p);
}
inline modbus_mapping_t* map(void* p) {
  return static_cast<modbus_mapping_t*>(p);
}

}  // namespace nf::hal::modbus::sim_server
