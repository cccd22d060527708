#include "nf/bench/campaign_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "nf/bench/campaign_runner.h"
#include "nf/bench/output_text.h"
#include "nf/input/json_input.h"
#include "report_svg.h"

namespace nf::bench {

namespace {

// One unit's report (or a single unit's, `unit` none): its trials scored against its own
// reference (for mean-of-trials the mean of its own trials: each unit has its own mounting and
// biases), the others counted as not completed, and the trail of its own and the campaign's events.
Report unitReport(const db::ResultSource& store, const db::CampaignRecord& campaign, const CampaignPlan& plan,
                  std::optional<db::CampaignUnit> unit) {
  const db::RowId campaign_id = campaign.id;
  const auto mine = [&](int row_unit) { return !unit || row_unit == unit->unit; };
  std::vector<db::FinishedTrial> finished;
  for (db::FinishedTrial& t : store.finishedTrials(campaign_id)) {
    if (mine(t.row.unit)) finished.push_back(std::move(t));
  }
  std::vector<TrialOutcome> outcomes;
  for (const ScoredTrial& s : scoreTrials(finished)) {
    TrialOutcome o;
    o.trial_id = std::to_string(s.trial.row.id);
    o.index = s.trial.row.index;
    o.algorithm = est::algorithmFromName(s.trial.row.algorithm).value_or(est::Algorithm::kFixed);
    o.azimuth_deg = s.trial.row.azimuth_deg;
    o.repeat = s.trial.row.repeat;
    o.status = OutcomeStatus::kCompleted;
    o.heading_error_deg = s.heading_error_deg;
    o.heading_sigma_deg = s.trial.result.heading_sigma_deg;
    o.predicted_sigma_deg = s.trial.result.predicted_sigma_deg.value_or(std::nan(""));
    o.converge_time_s = s.trial.result.converge_time_s;
    o.final_heading_deg = s.trial.result.final_heading_deg;
    o.reference_heading_deg = s.reference_heading_deg;
    o.attempts = s.trial.row.attempts;
    o.timing = s.trial.result.timing;
    outcomes.push_back(o);
  }
  const std::vector<db::TrialRow> rows = store.trials(campaign_id);
  for (const db::TrialRow& row : rows) {
    if (row.status == db::TrialStatus::kFinished || !mine(row.unit)) continue;
    TrialOutcome o;
    o.trial_id = std::to_string(row.id);
    o.index = row.index;
    o.algorithm = est::algorithmFromName(row.algorithm).value_or(est::Algorithm::kFixed);
    o.azimuth_deg = row.azimuth_deg;
    o.repeat = row.repeat;
    o.status = row.status == db::TrialStatus::kFailed    ? OutcomeStatus::kFailed
               : row.status == db::TrialStatus::kAborted ? OutcomeStatus::kAborted
                                                         : OutcomeStatus::kPending;
    o.attempts = row.attempts;
    outcomes.push_back(o);
  }
  ReportInfo info = reportInfoFromPlan(plan);
  if (unit) info.unit_under_test = {unit->model, unit->serial};
  info.campaign_id = campaign_id;
  info.nfbench_version = campaign.provenance.nfbench_version;
  info.completed = campaign.status == db::CampaignStatus::kCompleted;
  std::map<db::RowId, int> number_of;
  for (const db::TrialRow& row : rows) number_of[row.id] = row.index + 1;
  // The kinds an auditor follows; routine trial starts, finishes and gates are in --events.
  static const std::set<std::string> trail_kinds = {"campaign", "estop", "abort", "pause",
                                                    "resume",   "fault", "retry", "operator"};
  for (const db::StoredEvent& e : store.events(campaign_id)) {
    if (trail_kinds.count(e.event.kind) == 0) continue;
    if (unit && e.event.unit && *e.event.unit != unit->unit) continue;  // another unit's
    ReportInfo::TrailEvent t;
    t.time_utc = e.event.time_utc;
    if (e.trial_id) {
      const auto it = number_of.find(*e.trial_id);
      if (it != number_of.end()) t.trial_number = it->second;
    }
    t.kind = e.event.kind;
    t.message = e.event.message;
    info.trail.push_back(std::move(t));
  }
  // Oldest first by the time each happened: the desktop app stores an operator's action during a
  // run (a quit, an e-stop) when the run lets go of the database, after the runner's own lines.
  std::stable_sort(
      info.trail.begin(), info.trail.end(),
      [](const ReportInfo::TrailEvent& a, const ReportInfo::TrailEvent& b) { return a.time_utc < b.time_utc; });
  return computeReport(outcomes, plan.limits, info);
}

}  // namespace

StoredReport loadStoredReport(const db::ResultSource& store, std::optional<db::RowId> campaign_id,
                              std::optional<int> unit) {
  StoredReport out;
  if (!campaign_id) campaign_id = store.latestCampaignId();
  if (!campaign_id) throw std::runtime_error(store.label() + ": the database holds no campaign yet");
  const std::optional<db::CampaignRecord> campaign = store.campaign(*campaign_id);
  if (!campaign) throw std::runtime_error(store.label() + ": no campaign " + std::to_string(*campaign_id));
  out.campaign_id = *campaign_id;
  const std::string source = store.label() + ": campaign " + std::to_string(*campaign_id) + " plan";
  try {
    out.plan = campaignPlanFromStoredJson(input::parseJson(campaign->plan_json, source), source);
  } catch (const input::InputError& e) {
    throw std::runtime_error(e.what());
  }
  const bool completed = campaign->status == db::CampaignStatus::kCompleted;
  if (campaign->units.empty()) {
    if (unit && *unit != 0) {
      throw std::runtime_error(store.label() + ": campaign " + std::to_string(*campaign_id) +
                               " has one unit; there is no unit " + std::to_string(*unit + 1));
    }
    out.report = unitReport(store, *campaign, out.plan, std::nullopt);
  } else {
    const int chosen = unit.value_or(0);
    if (chosen < 0 || chosen >= static_cast<int>(campaign->units.size())) {
      throw std::runtime_error(store.label() + ": campaign " + std::to_string(*campaign_id) + " has " +
                               std::to_string(campaign->units.size()) + " units; there is no unit " +
                               std::to_string(chosen + 1));
    }
    for (const db::CampaignUnit& u : campaign->units) {
      UnitReport r;
      r.unit = u;
      r.report = unitReport(store, *campaign, out.plan, u);
      r.verdict = campaignVerdict(r.report, completed);
      out.units.push_back(std::move(r));
    }
    out.report = out.units[static_cast<std::size_t>(chosen)].report;
  }
  for (const db::AllanCurveRecord& c : store.allanCurves(*campaign_id)) {
    for (const db::AllanPoint& p : c.points) out.allan.push_back({c.dataset, p.tau_s, p.adev, p.adev_lo, p.adev_hi});
  }
  return out;
}

std::string formatUnitComparison(const StoredReport& report) {
  if (report.units.empty()) return "";
  std::ostringstream os;
  constexpr int kUnitWidth = 22;
  constexpr int kCellWidth = 26;
  os << "Units compared: RMS heading error [deg] of all azimuths, n, and each unit's verdict\n";
  os << std::left << std::setw(kUnitWidth) << "unit";
  const std::vector<est::Algorithm>& algorithms = report.plan.algorithms;
  for (est::Algorithm a : algorithms) os << std::setw(kCellWidth) << std::string(est::algorithmName(a));
  os << "verdict\n";
  for (const UnitReport& u : report.units) {
    os << std::setw(kUnitWidth) << terminalText(fmt::format("{} {}", u.unit.unit + 1, u.unit.serial));
    for (est::Algorithm a : algorithms) {
      const ReportRow* all = findRow(u.report, a, std::nullopt);
      os << std::setw(kCellWidth)
         << (all && all->n > 0
                 ? fmt::format("{:.3f} [{:.3f},{:.3f}] {}", all->rms_deg, all->rms_lo_deg, all->rms_hi_deg, all->n)
                 : std::string("-"));
    }
    os << u.verdict.word << " (" << campaignVerdictCounts(u.verdict) << ")\n";
  }
  return os.str();
}

namespace {

using report_detail::htmlText;

std::string demoted(const std::string& markdown) {
  std::istringstream in(markdown);
  std::string out;
  for (std::string line; std::getline(in, line);) out += (line.rfind('#', 0) == 0 ? "#" + line : line) + "\n";
  return out;
}

std::string htmlBody(const std::string& page) {
  const std::size_t open = page.find("<body>");
  const std::size_t close = page.rfind("</body>");
  if (open == std::string::npos || close == std::string::npos || close < open) return page;
  return page.substr(open + 6, close - open - 6);
}

std::string cellOf(const Report& r, est::Algorithm a) {
  const ReportRow* all = findRow(r, a, std::nullopt);
  if (!all || all->n == 0) return "—";
  return fmt::format("{:.3f} [{:.3f}, {:.3f}] (n {})", all->rms_deg, all->rms_lo_deg, all->rms_hi_deg, all->n);
}

}  // namespace

std::string formatUnitsReport(const StoredReport& report, const std::string& format, bool trials) {
  if (format == "csv") {
    if (trials) {
      std::string out;
      for (const UnitReport& u : report.units) {
        std::istringstream in(formatTrialsCsv(u.report));
        std::string line;
        std::getline(in, line);
        if (out.empty()) out = line + ",uut_serial\n";
        while (std::getline(in, line)) out += line + "," + csvField(u.unit.serial) + "\n";
      }
      return out;
    }
    std::string out = csvSummaryHeader() + "\n";
    for (const UnitReport& u : report.units) {
      for (const std::string& row : csvSummaryRows(u.report)) out += row + "\n";
    }
    return out;
  }
  const std::string& name = report.plan.name;
  if (format == "md") {
    std::ostringstream out;
    out << "# Campaign report: " << markdownText(name) << " (" << report.units.size() << " units)\n\n";
    out << "## Units compared\n\nRMS heading error [deg] of all azimuths with its 95 % interval, and each unit's "
           "verdict.\n\n| unit | serial | model |";
    for (est::Algorithm a : report.plan.algorithms) out << " " << est::algorithmName(a) << " |";
    out << " verdict |\n|---|---|---|";
    for (std::size_t i = 0; i < report.plan.algorithms.size(); ++i) out << "---|";
    out << "---|\n";
    for (const UnitReport& u : report.units) {
      out << "| " << u.unit.unit + 1 << " | " << markdownText(u.unit.serial) << " | " << markdownText(u.unit.model)
          << " |";
      for (est::Algorithm a : report.plan.algorithms) out << " " << cellOf(u.report, a) << " |";
      out << " " << u.verdict.word << " (" << campaignVerdictCounts(u.verdict) << ") |\n";
    }
    for (const UnitReport& u : report.units) {
      out << "\n## Unit " << u.unit.unit + 1 << ": " << markdownText(u.unit.serial) << "\n\n"
          << demoted(formatMarkdown(u.report));
    }
    return out.str();
  }
  std::ostringstream out;
  const std::string title = "Campaign report: " + name + " (" + std::to_string(report.units.size()) + " units)";
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << htmlText(title)
      << "</title>\n<style>\nbody{font-family:sans-serif;margin:2em;color:#222}\n"
      << "table{border-collapse:collapse;margin:0.5em 0 1.5em}\n"
      << "th,td{border:1px solid #bbb;padding:0.2em 0.5em}\nth{background:#eee}\ntd.num{text-align:right}\n"
      << "svg{font-size:12px;font-family:sans-serif}\nsection.unit{border-top:2px solid #888;margin-top:2em}\n"
      << "</style>\n</head>\n<body>\n<h1>" << htmlText(title) << "</h1>\n<h2>Units compared</h2>\n"
      << "<p>RMS heading error [deg] of all azimuths with its 95 % interval, and each unit's verdict.</p>\n"
      << "<table>\n<tr><th>unit</th><th>serial</th><th>model</th>";
  for (est::Algorithm a : report.plan.algorithms)
    out << "<th>" << htmlText(std::string(est::algorithmName(a))) << "</th>";
  out << "<th>verdict</th></tr>\n";
  for (const UnitReport& u : report.units) {
    out << "<tr><td class=\"num\">" << u.unit.unit + 1 << "</td><td>" << htmlText(u.unit.serial) << "</td><td>"
        << htmlText(u.unit.model) << "</td>";
    for (est::Algorithm a : report.plan.algorithms)
      out << "<td class=\"num\">" << htmlText(cellOf(u.report, a)) << "</td>";
    out << "<td>" << htmlText(u.verdict.word + " (" + campaignVerdictCounts(u.verdict) + ")") << "</td></tr>\n";
  }
  out << "</table>\n";
  for (const UnitReport& u : report.units) {
    out << "<section class=\"unit\">\n<h2>Unit " << u.unit.unit + 1 << ": " << htmlText(u.unit.serial) << "</h2>\n"
        << htmlBody(formatHtml(u.report, report.allan)) << "</section>\n";
  }
  out << "</body>\n</html>\n";
  return out.str();
}

std::string formatRmsTable(const Report& report) {
  std::ostringstream os;
  auto cell = [](const ReportRow* row) {
    if (!row || row->n == 0) return std::string("-");
    return fmt::format("{:.3f} [{:.3f},{:.3f}]", row->rms_deg, row->rms_lo_deg, row->rms_hi_deg);
  };
  constexpr int kAlgWidth = 16;
  constexpr int kCellWidth = 22;
  os << "RMS heading error [deg] with 95 % chi-square interval, " << terminalText(report.info.campaign_name) << "\n";
  os << std::left << std::setw(kAlgWidth) << "algorithm";
  for (double az : report.azimuths_deg) {
    os << std::setw(kCellWidth) << fmt::format("az {:g}", az);
  }
  os << std::setw(kCellWidth) << "all" << std::setw(6) << "n"
     << "predicted sigma\n";
  for (est::Algorithm a : report.algorithms) {
    os << std::setw(kAlgWidth) << std::string(est::algorithmName(a));
    for (double az : report.azimuths_deg) os << std::setw(kCellWidth) << cell(findRow(report, a, az));
    const ReportRow* all = findRow(report, a, std::nullopt);
    os << std::setw(kCellWidth) << cell(all) << std::setw(6) << (all ? all->n : 0);
    if (all && all->n > 0 && std::isfinite(all->predicted_sigma_deg)) {
      os << fmt::format("{:.3f}", all->predicted_sigma_deg);
    }
    os << "\n";
  }
  return os.str();
}

}  // namespace nf::bench
