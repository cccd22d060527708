#pragma once
// The turntable's ownership lock for a jog (docs/bench.md "Ownership"): `nfbench turntable` takes
// it for one command that moves the table, the desktop app's Hardware tab while it is connected to
// a table. It is the lock a campaign takes in the bench's database, on the same names (what the
// table's address reaches, hal/device_key.h), so a jog is refused while a campaign drives the
// table, and a campaign while a jog holds it. Stop and the emergency stop never take it.
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/database/records.h"

namespace nf::bench {

/// The lock names of a turntable, "turntable:KEY" for each key of what its Modbus address reaches;
/// none for the in-process simulated table, which no other process can drive.
std::vector<std::string> turntableLockResources(const TurntableConfig& config);

/// Who holds a lock, for a refusal: "pid 4242 on host 'bench-1' since 2026-…, campaign 3"; a holder
/// without a campaign (a jog) named by its program when it runs on this machine ("…, nfbench-gui").
std::string describeLockHolder(const db::LockHolder& holder);

/// A jog's hold on one turntable, released when destroyed.
class JogLock {
 public:
  /// Takes the locks of `config`'s table in the bench's database `db_path` (made if missing, as a
  /// run makes it; an older one is migrated, as by every writer). Throws OwnedElsewhere naming the
  /// live holder ("turntable tcp://… is held by another nfbench process (pid …, campaign 3; …"),
  /// db::StoreError when the database cannot be opened. A stale lock is taken over.
  JogLock(const std::string& db_path, const TurntableConfig& config);
  ~JogLock();
  JogLock(JogLock&& other) noexcept;
  JogLock& operator=(JogLock&& other) noexcept;
  JogLock(const JogLock&) = delete;
  JogLock& operator=(const JogLock&) = delete;

  const std::vector<std::string>& resources() const { return held_; }

 private:
  void release() noexcept;
  std::string db_path_;
  std::vector<std::string> held_;
};

}  // namespace nf::bench
