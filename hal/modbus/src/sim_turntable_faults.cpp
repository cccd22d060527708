// The simulated turntable server's injected faults (exceptions, delays, dropped links, a stuck
// encoder, a scheduled drive fault), its watchdog on wall time, and what tests observe of it.
#include <modbus.h>

#include <algorithm>

#include "nf/hal/modbus/sim_turntable_server.h"
#include "sim_server_detail.h"

namespace nf::hal::modbus {

using sim_server::kTickUs;
using sim_server::map;

void SimTurntableServer::injectFault(const RequestFault& fault) {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.push_back(fault);
}

void SimTurntableServer::injectException(int function, int address, std::uint8_t exception_code, int count) {
  RequestFault f;
  f.function = function;
  f.address = address;
  f.action = FaultAction::kException;
  f.exception_code = exception_code;
  f.count = count;
  injectFault(f);
}

void SimTurntableServer::delayReplies(std::chrono::milliseconds delay) {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.erase(std::remove_if(faults_.begin(), faults_.end(),
                               [](const RequestFault& f) {
                                 return f.action == FaultAction::kDelay && f.function == -1 && f.address == -1;
                               }),
                faults_.end());
  if (delay.count() > 0) {
    RequestFault f;
    f.action = FaultAction::kDelay;
    f.delay = delay;
    faults_.push_back(f);
  }
}

void SimTurntableServer::clearFaults() {
  std::lock_guard<std::mutex> lock(mutex_);
  faults_.clear();
}

void SimTurntableServer::dropConnections() {
  std::unique_lock<std::mutex> lock(mutex_);
  const std::uint64_t target = ++drop_requests_;
  wake();
  cv_.wait(lock, [&] { return drops_done_ >= target || !running_; });
}

void SimTurntableServer::stickEncoder(bool stuck) {
  world_.withTable([&](sim::TableModel& t) { t.setEncoderStuck(stuck); });
}

void SimTurntableServer::scheduleDriveFault(double time_s) {
  std::lock_guard<std::mutex> lock(mutex_);
  drive_fault_time_ = time_s;
}

std::uint64_t SimTurntableServer::requestCount(int function, int address) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = counts_.find({function, address});
  return it == counts_.end() ? 0 : it->second;
}

std::uint64_t SimTurntableServer::refusedConnections() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return refused_connections_;
}

std::size_t SimTurntableServer::clientCount() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return client_count_;
}

std::uint16_t SimTurntableServer::holdingWord(std::uint16_t address) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const modbus_mapping_t* m = map(mapping_);
  return address < m->nb_registers ? m->tab_registers[address] : 0;
}

void SimTurntableServer::watchdogLoop() {
  // Its own thread and its own time: whatever a client does to the serving thread (a slow frame,
  // a delayed reply), the watchdog and the scheduled faults are checked every tick.
  while (running_) {
    checkTimedFaults();
    std::unique_lock<std::mutex> lock(watchdog_mutex_);
    watchdog_cv_.wait_for(lock, std::chrono::microseconds(kTickUs), [this] { return !running_; });
  }
}

void SimTurntableServer::checkTimedFaults() {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  const modbus_mapping_t* m = map(mapping_);
  const auto timeout_ms = m->tab_registers[profile_.watchdog_timeout.address];
  world_.withTable([&](sim::TableModel& t) {
    if (drive_fault_time_ && t.time() >= *drive_fault_time_) {
      t.raiseFault(TurntableFault::kDriveFault);
      drive_fault_time_.reset();
    }
    const sim::TableState st = t.state();
    const bool moving = st.rate != 0.0 || (st.flags & status_bit::kMoving) != 0;
    if (timeout_ms == 0 || !moving) {
      watchdog_reference_ = now;
      return;
    }
    if (st.fault == TurntableFault::kNone && now - watchdog_reference_ > std::chrono::milliseconds(timeout_ms)) {
      t.raiseFault(TurntableFault::kWatchdog);
    }
  });
}

}  // namespace nf::hal::modbus
