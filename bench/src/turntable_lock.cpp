// The turntable's ownership lock for a jog (turntable_lock.h).
#include "nf/bench/turntable_lock.h"

#include <fstream>
#include <utility>

#include "nf/bench/campaign_runner.h"
#include "nf/database/store.h"
#include "nf/hal/device_key.h"

namespace nf::bench {
namespace {

// The machine id of a lock's process start, "BOOT_ID:START_TICKS:MACHINE_ID" (db::LockHolder).
std::string machineOf(const std::string& process_start) {
  const auto first = process_start.find(':');
  if (first == std::string::npos) return "";
  const auto second = process_start.find(':', first + 1);
  return second == std::string::npos ? "" : process_start.substr(second + 1);
}

// The program a live holder of this machine runs (/proc/PID/comm), or "".
std::string programOf(const db::LockHolder& holder) {
  const std::string machine = machineOf(holder.process_start);
  if (machine.empty() || machine != machineOf(db::thisProcess().process_start)) return "";
  if (!db::staleReason(holder).empty()) return "";  // gone, or its pid now runs another program
  std::ifstream in("/proc/" + std::to_string(holder.pid) + "/comm");
  std::string name;
  std::getline(in, name);
  return name;
}

}  // namespace

std::vector<std::string> turntableLockResources(const TurntableConfig& config) {
  std::vector<std::string> out;
  if (config.kind != TurntableKind::kModbus) return out;
  for (const std::string& key : hal::modbusDeviceKeys(hal::ModbusUrl::parse(config.url))) {
    out.push_back("turntable:" + key);
  }
  return out;
}

std::string describeLockHolder(const db::LockHolder& holder) {
  std::string out = "pid " + std::to_string(holder.pid) + " on host '" + holder.host + "' since " + holder.acquired_utc;
  if (holder.campaign_id) {
    out += ", campaign " + std::to_string(*holder.campaign_id);
  } else if (const std::string program = programOf(holder); !program.empty()) {
    out += ", " + program;
  }
  return out;
}

JogLock::JogLock(const std::string& db_path, const TurntableConfig& config) : db_path_(db_path) {
  const std::vector<std::string> resources = turntableLockResources(config);
  if (resources.empty()) return;
  db::Store store = db::Store::open(db_path);
  for (const std::string& r : resources) {
    if (const std::optional<db::LockHolder> holder = store.tryLock(r)) {
      for (const std::string& taken : held_) store.unlock(taken);
      held_.clear();
      throw OwnedElsewhere("turntable " + config.url + " is held by another nfbench process (" +
                           describeLockHolder(*holder) + "; lock '" + r + "' in " + db_path +
                           "): a jog waits for it to end; stop and the emergency stop still act");
    }
    held_.push_back(r);
  }
}

JogLock::~JogLock() {
  release();
}

JogLock::JogLock(JogLock&& other) noexcept
    : db_path_(std::move(other.db_path_)), held_(std::exchange(other.held_, {})) {}

JogLock& JogLock::operator=(JogLock&& other) noexcept {
  if (this != &other) {
    release();
    db_path_ = std::move(other.db_path_);
    held_ = std::exchange(other.held_, {});
  }
  return *this;
}

void JogLock::release() noexcept {
  if (held_.empty()) return;
  try {
    db::Store store = db::Store::open(db_path_);
    for (const std::string& r : held_) store.unlock(r);
  } catch (const std::exception&) {
    // Left behind, the lock is stale once this process has ended: the next run takes it over.
  }
  held_.clear();
}

}  // namespace nf::bench
