#pragma once
// A stored campaign as a Report (report.h): the finished trials scored against the campaign's
// reference, the others counted as not completed, the plan's limits, the east-gyro Allan curves.
// Shared by `nfbench report`, the end of `nfbench run` and the desktop app.
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/report.h"
#include "nf/database/store.h"  // db::ResultSource; its users also read a db::Store

namespace nf::bench {

struct StoredReport {
  db::RowId campaign_id = 0;
  CampaignPlan plan;
  Report report;
  std::vector<AllanCurveRow> allan;
};

/// Throws std::runtime_error naming the campaign when it does not exist or its plan does not parse.
/// `store` is the bench's SQLite file (db::Store) or the lab store (db::pg::LabReader).
StoredReport loadStoredReport(const db::ResultSource& store, std::optional<db::RowId> campaign_id = std::nullopt);

/// The RMS table alone (rows algorithm, columns azimuth then all; RMS [95 % interval] in degrees),
/// as fixed-width text for a terminal.
std::string formatRmsTable(const Report& report);

}  // namespace nf::bench
