// Ownership locks (docs/database.md "Locks"): one process runs a campaign and drives a bench's
// devices at a time; a holder is told from a stale lock by its machine, boot, pid and process start.
#include "store_internal.h"

#include <signal.h>  // NOLINT(modernize-deprecated-headers): kill() is POSIX, declared by <signal.h> only
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <sstream>

namespace nf::db {

using namespace detail;  // the shared helpers of store_internal.h

// ---- ownership locks ----------------------------------------------------------------------------
namespace {

std::string readFirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// Field 22 of /proc/PID/stat (start time in clock ticks after boot); "" when the process is gone
// or a zombie (killed, not yet reaped: it holds nothing any more).
std::string startTicks(std::int64_t pid) {
  const std::string stat = readFirstLine("/proc/" + std::to_string(pid) + "/stat");
  const auto close = stat.rfind(')');  // the command name may hold spaces and parentheses
  if (close == std::string::npos) return "";
  std::istringstream rest(stat.substr(close + 2));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
    if (i == 3 && (field == "Z" || field == "X")) return "";
    if (i == 22) return field;
  }
  return "";
}

std::string bootId() {
  return readFirstLine("/proc/sys/kernel/random/boot_id");
}

// The machine's id (machine-id(5): set at install, kept across boots and renames), or "" where
// there is none. A lock records it, so that a lock of this machine is known as such after the
// host name changed, and one of another machine sharing the file (its boot id differs too) is not
// taken for a reboot of this one.
std::string machineId() {
  for (const char* path : {"/etc/machine-id", "/var/lib/dbus/machine-id"}) {
    const std::string id = readFirstLine(path);
    if (!id.empty()) return id;
  }
  return "";
}

// "BOOT_ID:START_TICKS:MACHINE_ID" (locks written before the machine id: "BOOT_ID:START_TICKS").
std::string processStart(std::int64_t pid) {
  const std::string ticks = startTicks(pid);
  if (ticks.empty()) return "";
  return bootId() + ":" + ticks + ":" + machineId();
}

struct StartParts {
  std::string boot;
  std::string ticks;
  std::string machine;
};

StartParts splitStart(const std::string& text) {
  StartParts p;
  const auto a = text.find(':');
  p.boot = text.substr(0, a);
  if (a == std::string::npos) return p;
  const auto b = text.find(':', a + 1);
  p.ticks = text.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
  if (b != std::string::npos) p.machine = text.substr(b + 1);
  return p;
}

LockHolder readLock(SQLite::Statement& st, const std::string& path) {
  const RowReader row(st, path, "locks", rowIdAt(st, 6));
  LockHolder h;
  h.resource = text(st.getColumn(0));
  h.campaign_id = row.optInteger(1);
  h.pid = row.integer(2);
  h.host = text(st.getColumn(3));
  h.process_start = text(st.getColumn(4));
  h.acquired_utc = text(st.getColumn(5));
  return h;
}

constexpr const char* kLockColumns =
    "SELECT resource, campaign_id, pid, host, process_start, acquired_utc, rowid FROM locks";

}  // namespace

LockHolder thisProcess() {
  LockHolder h;
  h.pid = static_cast<std::int64_t>(::getpid());
  h.host = hostName();
  h.process_start = processStart(h.pid);
  return h;
}

std::string staleReason(const LockHolder& holder) {
  const StartParts held = splitStart(holder.process_start);
  const std::string boot = bootId();
  const std::string machine = machineId();
  // This machine's lock? By the machine id where both have one; else by the boot id (equal: this
  // machine, this boot) or, for a lock of an earlier boot, the host name.
  const bool this_machine = !held.machine.empty() && !machine.empty()
                                ? held.machine == machine
                                : (!held.boot.empty() && held.boot == boot) || holder.host == hostName();
  if (!this_machine) return "";  // another machine's process cannot be checked from here
  const std::string pid = std::to_string(holder.pid);
  if (!held.boot.empty() && held.boot != boot) return "this host has restarted since (another boot id)";
  if (holder.pid <= 0) return "no process recorded";
  if (::kill(static_cast<pid_t>(holder.pid), 0) != 0 && errno == ESRCH) return "pid " + pid + " is not running";
  // The pid is in use: by the holder, or by a later process that was given the same pid.
  const std::string now = startTicks(holder.pid);
  if (now.empty()) return "pid " + pid + " has ended";
  if (!held.ticks.empty() && now != held.ticks) return "pid " + pid + " now belongs to a later process";
  return "";
}

bool holderIsGone(const LockHolder& holder) {
  return !staleReason(holder).empty();
}

std::optional<LockHolder> Store::tryLock(const std::string& resource, std::optional<RowId> campaign_id) {
  impl_->requireWritable("take a lock");
  return impl_->guarded("take lock '" + resource + "'", [&]() -> std::optional<LockHolder> {
    SQLite::Transaction tx(impl_->db, SQLite::TransactionBehavior::IMMEDIATE);
    const LockHolder me = thisProcess();
    SQLite::Statement get(impl_->db, std::string(kLockColumns) + " WHERE resource = ?");
    get.bind(1, resource);
    if (get.executeStep()) {
      const LockHolder held = readLock(get, impl_->path);
      // Not by host name: the host may be renamed while a campaign runs.
      const bool mine = held.pid == me.pid && held.process_start == me.process_start;
      if (!mine && !holderIsGone(held)) return held;
    }
    get.reset();
    SQLite::Statement put(impl_->db,
                          "INSERT OR REPLACE INTO locks (resource, campaign_id, pid, host, process_start, "
                          "acquired_utc) VALUES (?, ?, ?, ?, ?, ?)");
    put.bind(1, resource);
    bindOpt(put, 2, campaign_id);
    put.bind(3, me.pid);
    put.bind(4, me.host);
    put.bind(5, me.process_start);
    put.bind(6, nowUtc());
    put.exec();
    tx.commit();
    return std::nullopt;
  });
}

void Store::unlock(const std::string& resource) {
  impl_->requireWritable("release a lock");
  impl_->guarded("release lock '" + resource + "'", [&] {
    const LockHolder me = thisProcess();
    SQLite::Statement st(impl_->db, "DELETE FROM locks WHERE resource = ? AND pid = ? AND process_start = ?");
    st.bind(1, resource);
    st.bind(2, me.pid);
    st.bind(3, me.process_start);
    st.exec();
  });
}

void Store::breakLock(const std::string& resource) {
  impl_->requireWritable("break a lock");
  impl_->guarded("break lock '" + resource + "'", [&] {
    SQLite::Statement st(impl_->db, "DELETE FROM locks WHERE resource = ?");
    st.bind(1, resource);
    st.exec();
  });
}

std::vector<LockHolder> Store::locks() const {
  return impl_->guarded("list locks", [&] {
    std::vector<LockHolder> out;
    SQLite::Statement st(impl_->db, std::string(kLockColumns) + " ORDER BY resource");
    while (st.executeStep()) out.push_back(readLock(st, impl_->path));
    return out;
  });
}

}  // namespace nf::db
