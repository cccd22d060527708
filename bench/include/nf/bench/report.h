#pragma once
// Campaign reports (docs/reports.md): statistics of the heading error
// per algorithm × azimuth and per algorithm overall, per-trial tables, the heading error against
// azimuth, and the Allan deviation of the equivalent east gyro before and after compensation.
// Formats: CSV (the contract `report` columns of docs/reports.md first), Markdown and a self-contained HTML page.
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/database/records.h"
#include "nf/estimation/algorithm.h"

namespace nf::bench {

enum class OutcomeStatus {
  kCompleted,  ///< "completed": has a result; the only status that enters the statistics
  kFailed,     ///< "failed": gates or device errors after all attempts
  kAborted,    ///< "aborted": stopped by the operator
  kPending,    ///< "pending": not run (yet)
};
std::string_view outcomeStatusName(OutcomeStatus status);
std::optional<OutcomeStatus> outcomeStatusFromName(std::string_view name);

/// One trial as the report sees it (lab units, as stored in the database).
struct TrialOutcome {
  std::string trial_id;  ///< database id or any label; shown in the per-trial table
  int index = 0;         ///< position in the run order
  est::Algorithm algorithm = est::Algorithm::kFixed;
  double azimuth_deg = 0.0;
  int repeat = 0;
  OutcomeStatus status = OutcomeStatus::kCompleted;
  double heading_error_deg = 0.0;         ///< final heading − reference, wrapped to (−180, 180]
  double heading_sigma_deg = 0.0;         ///< σ the filter reported for its heading
  double predicted_sigma_deg = 0.0;       ///< σ of the true error predicted by covariance analysis
  std::optional<double> converge_time_s;  ///< absent: never stayed within the threshold
  double final_heading_deg = 0.0;
  double reference_heading_deg = 0.0;
  /// Verdict as judged when the trial ran. The report re-judges every completed trial with the
  /// limits it is given (so a report with new limits is consistent); this one is not used there.
  std::optional<Verdict> verdict;
  int attempts = 0;  ///< attempts made (0: never started)
  /// How the table angle was put on IMU time and what it cost (db::TimingColumns; docs/bench.md
  /// "Timing without a latch"). The report lists the trials whose method is not the latch.
  db::TimingColumns timing;
};

/// One row of `allan_curves` (docs/database.md): dataset is e.g. "before" / "after"
/// compensation; adev, lo, hi in deg/h.
struct AllanCurveRow {
  std::string dataset;
  double tau_s = 0.0;
  double adev = 0.0;
  double lo = 0.0;
  double hi = 0.0;
};

/// Statistics of the completed trials of one algorithm at one azimuth, or overall.
/// Undefined values (no trials; std with n < 2) are NaN and print as empty (CSV) or "—".
struct ReportRow {
  est::Algorithm algorithm = est::Algorithm::kFixed;
  std::optional<double> azimuth_deg;  ///< nullopt: the algorithm's overall row ("all")
  int n = 0;                          ///< completed trials with a finite heading error
  double rms_deg = 0.0;               ///< sqrt(Σe²/n)
  double rms_lo_deg = 0.0;            ///< 95 % χ² interval of the RMS (n dof; docs/reports.md)
  double rms_hi_deg = 0.0;
  double mean_deg = 0.0;
  double std_deg = 0.0;  ///< sample standard deviation (n − 1)
  double max_abs_deg = 0.0;
  double reported_sigma_deg = 0.0;   ///< mean reported σ (over the trials whose σ is finite)
  double predicted_sigma_deg = 0.0;  ///< mean predicted σ of the true error (likewise; NaN = none)
  double consistency = 0.0;          ///< rms_deg / reported_sigma_deg (> 1: the filter is optimistic)
  double rms_over_predicted = 0.0;   ///< rms_deg / predicted_sigma_deg (≈ 1: the bench behaves as modelled)
  int n_pass = 0;
  int n_marginal = 0;
  int n_fail = 0;
  int n_not_completed = 0;            ///< failed, aborted or pending trials of this group
  int n_converged = 0;                ///< completed trials with a converge time
  double mean_converge_time_s = 0.0;  ///< over the converged ones
};

/// What the report says about itself (title, the reference note).
struct ReportInfo {
  std::string campaign_name;
  ReferenceSource reference = ReferenceSource::kTruth;
  std::optional<double> surveyed_heading_deg;
  double converge_threshold_deg = 0.1;
  UnitUnderTest unit_under_test;  ///< who and what was tested (empty: not given)
  std::string operator_name;
  /// A stored campaign's provenance: the version of nfbench that ran it (empty: not from a store).
  std::string nfbench_version;
  /// A stored campaign's own: its id and whether it completed (absent: outcomes not from a store).
  std::optional<long long> campaign_id;
  std::optional<bool> completed;
  /// What an auditor looks for in a stored campaign's events: e-stops, aborts, pauses, resumes,
  /// faults, retries and the operator's actions, oldest first.
  struct TrailEvent {
    std::string time_utc;
    int trial_number = 0;  ///< 1-based as the screen numbers trials; 0: the campaign's
    std::string kind;
    std::string message;
  };
  std::vector<TrailEvent> trail;
};
ReportInfo reportInfoFromPlan(const CampaignPlan& plan);
/// "Unit under test: MODEL, serial SERIAL. Operator: NAME." ("" when none is given): the line every
/// report and the desktop app's Results tab show.
std::string unitUnderTestNote(const ReportInfo& info);

struct Report {
  ReportInfo info;
  std::vector<double> azimuths_deg;        ///< every azimuth seen, ascending
  std::vector<est::Algorithm> algorithms;  ///< every algorithm seen, in kAllAlgorithms order
  /// Per algorithm (algorithms order): its azimuth rows ascending, then its overall row.
  std::vector<ReportRow> rows;
  std::vector<TrialOutcome> trials;                   ///< all outcomes, sorted by index
  std::map<est::Algorithm, AcceptanceLimits> limits;  ///< as used for the verdict counts
  std::map<int, Verdict> verdicts;                    ///< trial index -> verdict of each completed trial
};

/// The campaign's verdict as the desktop app's banner shows it: its worst trial's, and "STOPPED"
/// while it is not completed; trials without a result keep it open.
struct CampaignVerdict {
  std::string word;  ///< PASS | MARGINAL | FAIL | STOPPED
  int pass = 0;
  int marginal = 0;
  int fail = 0;
  int without_result = 0;
};
CampaignVerdict campaignVerdict(const Report& report, bool completed);
/// "Campaign 3: PASS — 4 pass, 0 marginal, 0 fail" (", 2 without a result" when some are open).
std::string campaignVerdictLine(const CampaignVerdict& verdict, long long campaign_id);
/// The line's two parts, for a display that sets them apart: "Campaign 3: PASS" and "4 pass, ...";
/// the line is head + " — " + counts.
std::string campaignVerdictHead(const CampaignVerdict& verdict, long long campaign_id);
std::string campaignVerdictCounts(const CampaignVerdict& verdict);

/// Group and summarise. Azimuths are grouped when they agree within 1e-6 deg. An algorithm with
/// no entry in `limits` uses defaultLimits().
Report computeReport(const std::vector<TrialOutcome>& outcomes,
                     const std::map<est::Algorithm, AcceptanceLimits>& limits, const ReportInfo& info = {});

/// The row for (algorithm, azimuth) or the overall row (azimuth nullopt); nullptr if absent.
const ReportRow* findRow(const Report& report, est::Algorithm algorithm, std::optional<double> azimuth_deg);

/// Header `algorithm,azimuth_deg,n,rms_deg,rms_lo_deg,rms_hi_deg,mean_deg,std_deg,max_abs_deg,
/// predicted_sigma_deg` (docs/reports.md, exactly) then `reported_sigma_deg,consistency,n_pass,
/// n_marginal,n_fail,n_not_completed,n_converged,mean_converge_time_s,rms_over_predicted,uut_model,uut_serial,
/// operator`; one line per row of report.rows, `all` as the azimuth of overall rows; every row names the unit under
/// test, so tables of several campaigns concatenate; numbers read back as the same double.
std::string formatCsv(const Report& report);
/// formatCsv's header and its rows, each without its line end. A field may hold a quoted line
/// break (an operator's name), so a table that prefixes each row (formatLabCsv) takes the rows from
/// here rather than splitting the text at newlines.
std::string csvSummaryHeader();
std::vector<std::string> csvSummaryRows(const Report& report);
/// The per-trial table as CSV: `trial,algorithm,azimuth_deg,repeat,status,attempts,
/// final_heading_deg,reference_heading_deg,heading_error_deg,heading_sigma_deg,
/// predicted_sigma_deg,converge_time_s,verdict,db_trial_id`; trial and repeat from 1, as the
/// desktop app numbers them.
std::string formatTrialsCsv(const Report& report);
/// A table of the Markdown and HTML reports: header cells, which columns are numbers (right-aligned)
/// and rows of cells as the reports print them.
struct ReportTable {
  std::vector<std::string> header;
  std::vector<bool> numeric;
  std::vector<std::vector<std::string>> rows;
};
/// The trials whose table angle did not come from the latch (docs/bench.md "Timing without a
/// latch"): how each was timed, its poll round trip, the IMU clock, the angle's residual and the
/// heading it may cost. No rows when every trial had the latch. The reports and the Results tab
/// show this one table.
ReportTable timingTable(const Report& report);
/// Markdown: title, reference note, RMS table (rows algorithm, columns azimuth, then "all"; the
/// paper's Fig. 7), mean-error table of the same shape, per-algorithm statistics, per-trial table.
std::string formatMarkdown(const Report& report);
/// A self-contained HTML page (no external resources): the same tables, one inline SVG panel per
/// algorithm of heading error against azimuth (own symmetric axis, ±RMS dashed), and, if `allan`
/// is not empty, the Allan deviation curves (log-log SVG, one polyline per dataset, bounds dashed)
/// with a table.
std::string formatHtml(const Report& report, const std::vector<AllanCurveRow>& allan = {});

/// A campaign's event history (docs/reports.md "Events"): `time_utc,trial,kind,message`, one line per
/// event in stored order; `trial` is the trial's number as the queue and the messages give it (plan
/// index + 1; empty for campaign-wide events), from `trial_index` (trial row id -> plan index).
std::string formatEventsCsv(const std::vector<db::StoredEvent>& events, const std::map<db::RowId, int>& trial_index);
/// The same history as a Markdown table.
std::string formatEventsMarkdown(const std::vector<db::StoredEvent>& events,
                                 const std::map<db::RowId, int>& trial_index);

}  // namespace nf::bench
