#pragma once
// Reports across campaigns, benches and units (docs/lab-store.md "Reports"): the RMS tables of
// every campaign of a selection, and a unit's history (RMS per algorithm per campaign in time
// order, with its χ² interval, so drift shows). They read any db::ResultSource: the lab store, or
// one bench's file.
#include <string>
#include <vector>

#include "nf/bench/campaign_report.h"
#include "nf/database/result_source.h"

namespace nf::bench {

/// Which campaigns a lab report covers; an empty field selects everything.
struct CampaignSelection {
  std::string bench_id;
  std::string uut_serial;
  std::string since;  ///< ISO-8601 date or UTC time: campaigns started at or after it
};

/// Throws std::runtime_error naming `option` unless `since` is YYYY-MM-DD, optionally followed by
/// THH:MM[:SS[.fff]][Z].
void checkSince(const std::string& since, const std::string& option);

/// The selected campaigns in time order (started_utc, then uuid): the same order in every store.
std::vector<db::CampaignRecord> selectCampaigns(const db::ResultSource& source, const CampaignSelection& selection);

struct CampaignReport {
  db::CampaignRecord campaign;
  StoredReport stored;
};
/// loadStoredReport of each selected campaign, its trials named by their uuid (trial_id), so the
/// per-trial tables agree between stores too.
std::vector<CampaignReport> loadLabReport(const db::ResultSource& source, const CampaignSelection& selection);

/// formatCsv of every campaign, one header: each line starts with bench_id,campaign (its uuid),
/// started_utc, so the same campaign reads the same from the bench's file and the lab store.
std::string formatLabCsv(const std::vector<CampaignReport>& reports);
/// A section per campaign (bench, uuid, start) with its formatMarkdown.
std::string formatLabMarkdown(const std::vector<CampaignReport>& reports);

/// `uut_serial,uut_model,bench_id,campaign,started_utc,algorithm,n,rms_deg,rms_lo_deg,rms_hi_deg,
/// predicted_sigma_deg`: per unit (by serial), its campaigns in time order, each algorithm's overall
/// RMS with its 95 % χ² interval (the report's own, docs/reports.md).
std::string formatHistoryCsv(const std::vector<CampaignReport>& reports);
/// The same as one Markdown table per unit.
std::string formatHistoryMarkdown(const std::vector<CampaignReport>& reports);

}  // namespace nf::bench
