#pragma once
// The unfinished campaigns of a database that a plan can continue: what the desktop app offers to
// resume after a restart, and what `nfbench run --resume` picks from (docs/bench.md "Resume").
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/database/store.h"

namespace nf::bench {

struct ResumableCampaign {
  db::RowId id = 0;
  std::string name;
  db::CampaignStatus status = db::CampaignStatus::kPlanned;
  int finished = 0;  ///< trials finished so far
  int planned = 0;   ///< trials of the plan
  std::string uut_model;
  std::string uut_serial;
  std::string operator_name;
  std::string created_utc;
  /// The plan as the campaign stored it, unit and operator included: resuming runs exactly this
  /// plan, so the CLI's `--resume` with the same unit finds the same campaign.
  CampaignPlan plan;
  /// The stored plan equals the given one, unit under test and operator included.
  bool same_unit = false;
};

/// Unfinished campaigns (not completed) whose stored plan is `plan` apart from the unit under test
/// and the operator, newest first. A stored plan that no longer parses is skipped: it is not this
/// plan.
std::vector<ResumableCampaign> resumableCampaigns(const db::Store& store, const CampaignPlan& plan);

/// "campaign 3 (serial SN-1, 4 of 8 trials finished, aborted)" for dialogs and the event log.
std::string describeResumable(const ResumableCampaign& campaign);

}  // namespace nf::bench
