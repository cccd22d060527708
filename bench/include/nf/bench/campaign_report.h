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

/// One unit of a multi-unit campaign, reported on its own (docs/reports.md "Several units").
struct UnitReport {
  db::CampaignUnit unit;  ///< position, serial, model
  Report report;          ///< its trials only, scored against its own reference
  CampaignVerdict verdict;
};

struct StoredReport {
  db::RowId campaign_id = 0;
  CampaignPlan plan;
  /// A single unit's report; with several units, the chosen unit's (loadStoredReport's `unit`,
  /// default the first).
  Report report;
  std::vector<AllanCurveRow> allan;
  /// A multi-unit campaign's units, each with its own report and verdict, unit order; empty for a
  /// single unit.
  std::vector<UnitReport> units;
};

/// Throws std::runtime_error naming the campaign when it does not exist or its plan does not parse.
/// `store` is the bench's SQLite file (db::Store) or the lab store (db::pg::LabReader).
/// `unit` (0-based, multi-unit campaigns) picks the unit `report` holds; out of range is refused.
StoredReport loadStoredReport(const db::ResultSource& store, std::optional<db::RowId> campaign_id = std::nullopt,
                              std::optional<int> unit = std::nullopt);
/// A multi-unit campaign's units side by side (rows unit, columns algorithm: RMS of all azimuths,
/// n, verdict counts and the unit's verdict), as fixed-width text; "" for a single unit.
std::string formatUnitComparison(const StoredReport& report);

/// A multi-unit campaign's report in `format` ("csv", "md", "html"; docs/reports.md "Several
/// units"): the units compared (md, html), then each unit's own report. CSV: every unit's summary
/// rows (they carry its serial), or with `trials` its trials with a uut_serial column added.
std::string formatUnitsReport(const StoredReport& report, const std::string& format, bool trials = false);

/// The RMS table alone (rows algorithm, columns azimuth then all; RMS [95 % interval] in degrees),
/// as fixed-width text for a terminal.
std::string formatRmsTable(const Report& report);

}  // namespace nf::bench
