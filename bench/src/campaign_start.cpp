// What a run writes to before its first trial: its locks and its campaign row (campaign_start.h).
#include "campaign_start.h"

#include <stdexcept>

#include <nlohmann/json.hpp>

#include "nf/bench/parameter_file.h"
#include "nf/bench/turntable_lock.h"
#include "nf/estimation/algorithm.h"
#include "nf/input/json_input.h"

namespace nf::bench::run_detail {
namespace {

std::optional<db::RowId> findResumable(const db::Store& store, const std::string& plan_json) {
  const nlohmann::json wanted = input::parseJson(plan_json, "the campaign plan");
  std::optional<db::RowId> found;
  for (const db::CampaignRecord& c : store.campaigns()) {
    if (c.status == db::CampaignStatus::kCompleted) continue;
    nlohmann::json stored;
    try {
      stored = input::parseJson(c.plan_json, "campaign " + std::to_string(c.id) + " plan");
    } catch (const std::exception&) {
      continue;
    }
    if (stored == wanted) found = c.id;  // the latest one wins
  }
  return found;
}

/// --campaign-id: the campaign must exist, be unfinished and have been run with this plan (its
/// trial rows are this plan's trials).
void checkResumable(const db::Store& store, db::RowId id, const std::string& plan_json) {
  const std::optional<db::CampaignRecord> c = store.campaign(id);
  const std::string which = "--campaign-id " + std::to_string(id);
  if (!c) throw std::runtime_error(which + ": the database has no such campaign");
  if (c->status == db::CampaignStatus::kCompleted) throw std::runtime_error(which + ": the campaign is completed");
  bool same = false;
  try {
    same = nlohmann::json::parse(c->plan_json) == nlohmann::json::parse(plan_json);
  } catch (const std::exception&) {
    // A stored plan that does not parse is not this plan: `same` stays false and says so below.
  }
  if (!same) throw std::runtime_error(which + ": the campaign was run with another plan than --campaign");
}

db::PlannedTrial plannedTrial(const TrialSpec& s, int unit) {
  return {s.index, s.azimuth_deg, std::string(est::algorithmName(s.algorithm)), s.repeat, unit};
}

/// Every unit has its own row of each plan trial (a single unit: unit 0).
int unitRows(const CampaignPlan& plan) {
  return hasUnits(plan) ? static_cast<int>(plan.units.size()) : 1;
}

}  // namespace

RunLocks::~RunLocks() {
  for (const std::string& r : held_) {
    try {
      store_.unlock(r);
    } catch (const std::exception&) {
      // A stale lock of this pid is taken over by the next run on this host.
    }
  }
}

void RunLocks::name(db::RowId campaign) {
  // Taken again by their holder: tryLock rewrites the row with the campaign.
  for (const std::string& r : held_) (void)store_.tryLock(r, campaign);  // held: never refused
}

void RunLocks::lock(const std::string& resource, std::optional<db::RowId> campaign, const std::string& what) {
  std::optional<db::LockHolder> before;
  for (const db::LockHolder& h : store_.locks()) {
    if (h.resource == resource) before = h;
  }
  const std::string stale_why = before ? db::staleReason(*before) : std::string();
  const db::LockHolder me = db::thisProcess();
  const bool mine = before && before->pid == me.pid && before->process_start == me.process_start;
  // This process's own hold (the desktop app's Hardware tab on the campaign's table) is kept as it
  // is, and not released at the end of the run: the tab still holds the table then.
  if (mine) return;
  if (const std::optional<db::LockHolder> holder = store_.tryLock(resource, campaign)) {
    throw OwnedElsewhere(what + " is owned by another nfbench process (" + describeLockHolder(*holder) +
                         "): wait for it to end or stop it");
  }
  held_.push_back(resource);
  if (before && log_) {
    log_("took over the lock of " + what + " from pid " + std::to_string(before->pid) + " on host '" + before->host +
         "' (no longer running: " + (stale_why.empty() ? "released meanwhile" : stale_why) + ")");
  }
}

db::RowId openCampaign(const CampaignPlan& plan, const est::Parameters& params, const std::vector<TrialSpec>& specs,
                       const std::string& plan_json, db::Store& store, const DeviceSession& devices,
                       const RunOptions& options, RunLocks& locks, const LogFn& log) {
  for (const std::string& r : devices.exclusiveResources()) locks.lock(r, std::nullopt, "the bench's " + r);
  if (options.resume) {
    std::optional<db::RowId> id = options.campaign_id ? options.campaign_id : findResumable(store, plan_json);
    if (options.campaign_id) checkResumable(store, *options.campaign_id, plan_json);
    if (!id || !store.campaign(*id)) {
      throw std::runtime_error("--resume: the database holds no unfinished campaign of this plan");
    }
    locks.lock("campaign:" + std::to_string(*id), *id, "campaign " + std::to_string(*id));
    locks.name(*id);
    // Another process may have completed it while we looked for it.
    if (store.campaign(*id)->status == db::CampaignStatus::kCompleted) {
      throw std::runtime_error("--resume: campaign " + std::to_string(*id) + " has just been completed");
    }
    if (log) log("resuming campaign " + std::to_string(*id));
    // A crash between creating the campaign and inserting its plan leaves trials missing:
    // add them now, so resuming still runs the whole plan.
    std::vector<db::PlannedTrial> missing;
    const std::vector<db::TrialRow> existing = store.trials(*id);
    for (const TrialSpec& s : specs) {
      for (int unit = 0; unit < unitRows(plan); ++unit) {
        bool found = false;
        for (const db::TrialRow& r : existing) found |= r.index == s.index && r.unit == unit;
        if (!found) missing.push_back(plannedTrial(s, unit));
      }
    }
    if (!missing.empty()) store.insertPlannedTrials(*id, missing);
    return *id;
  }
  db::NewCampaign c;
  c.name = plan.name;
  c.plan_json = plan_json;
  c.parameters_json = parametersToJson(params).dump();
  c.provenance.nfbench_version = options.nfbench_version;
  c.provenance.host = db::hostName();
  c.provenance.bench_id = options.bench_id.empty() ? plan.bench_id : options.bench_id;
  c.provenance.devices = devices.identities();
  c.provenance.uut_model = plan.unit_under_test.model;
  c.provenance.uut_serial = plan.unit_under_test.serial;
  c.provenance.operator_name = plan.operator_name;
  if (hasUnits(plan)) {
    for (std::size_t i = 0; i < plan.units.size(); ++i) {
      c.units.push_back({static_cast<int>(i), plan.units[i].serial, plan.units[i].model});
    }
  }
  const db::RowId id = store.createCampaign(c);
  locks.lock("campaign:" + std::to_string(id), id, "campaign " + std::to_string(id));
  locks.name(id);
  std::vector<db::PlannedTrial> planned;
  for (const TrialSpec& s : specs) {
    for (int unit = 0; unit < unitRows(plan); ++unit) planned.push_back(plannedTrial(s, unit));
  }
  store.insertPlannedTrials(id, planned);
  return id;
}

}  // namespace nf::bench::run_detail
