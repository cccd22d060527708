// Ownership locks (docs/database.md "Locks"): one process runs a campaign and drives a bench's
// devices at a time; a holder is told from a stale lock by its pid, host and process start time.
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

std::string processStart(std::int64_t pid) {
  const std::string ticks = startTicks(pid);
  if (ticks.empty()) return "";
  return readFirstLine("/proc/sys/kernel/random/boot_id") + ":" + ticks;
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

bool holderIsGone(const LockHolder& holder) {
  if (holder.host != hostName()) return false;  // another host's process cannot be checked from here
  if (holder.pid <= 0) return true;
  if (::kill(static_cast<pid_t>(holder.pid), 0) != 0 && errno == ESRCH) return true;
  // The pid is in use: by the holder, or by a later process that was given the same pid (after
  // the holder died, or after a reboot).
  const std::string now = processStart(holder.pid);
  return now.empty() || (!holder.process_start.empty() && now != holder.process_start);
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
      const bool mine = held.host == me.host && held.pid == me.pid && held.process_start == me.process_start;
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
    SQLite::Statement st(impl_->db, "DELETE FROM locks WHERE resource = ? AND pid = ? AND host = ?");
    st.bind(1, resource);
    st.bind(2, me.pid);
    st.bind(3, me.host);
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
