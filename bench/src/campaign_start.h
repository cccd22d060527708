#pragma once
// Private to bench/: what a run writes to before its first trial. The locks it holds in the store
// (the bench's devices, the campaign) and the campaign row itself: a new campaign with its plan and
// planned trials, or the unfinished campaign of this plan that --resume continues.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_runner.h"
#include "nf/database/store.h"

namespace nf::bench::run_detail {

using LogFn = std::function<void(const std::string&)>;

/// The locks of one run, released when it ends (a stale lock of this pid is taken over by the next
/// run on this host).
class RunLocks {
 public:
  RunLocks(db::Store& store, LogFn log) : store_(store), log_(std::move(log)) {}
  RunLocks(const RunLocks&) = delete;
  RunLocks& operator=(const RunLocks&) = delete;
  ~RunLocks();

  /// Takes the lock on `resource` or throws OwnedElsewhere naming its live holder. A lock this
  /// process holds already (not for this run) is left as it is, also at the end.
  void lock(const std::string& resource, std::optional<db::RowId> campaign, const std::string& what);
  /// Records `campaign` on every lock held (the devices, locked before the campaign had its row),
  /// so a jog refused by them names the campaign.
  void name(db::RowId campaign);

 private:
  db::Store& store_;
  LogFn log_;
  std::vector<std::string> held_;
};

/// The campaign this run writes to, locked: with options.resume the one to continue (the trials a
/// crash left out of it added), else a new one. The devices are locked first, so a refusal comes
/// before anything is written. Throws std::runtime_error for a campaign --resume cannot continue,
/// OwnedElsewhere for a lock another live process holds.
db::RowId openCampaign(const CampaignPlan& plan, const est::Parameters& params, const std::vector<TrialSpec>& specs,
                       const std::string& plan_json, db::Store& store, const DeviceSession& devices,
                       const RunOptions& options, RunLocks& locks, const LogFn& log);

}  // namespace nf::bench::run_detail
