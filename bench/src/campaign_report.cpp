#include "nf/bench/campaign_report.h"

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

namespace nf::bench {

StoredReport loadStoredReport(const db::ResultSource& store, std::optional<db::RowId> campaign_id) {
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

  std::vector<TrialOutcome> outcomes;
  for (const ScoredTrial& s : scoreTrials(store.finishedTrials(*campaign_id))) {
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
  for (const db::TrialRow& row : store.trials(*campaign_id)) {
    if (row.status == db::TrialStatus::kFinished) continue;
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
  ReportInfo info = reportInfoFromPlan(out.plan);
  info.campaign_id = *campaign_id;
  info.nfbench_version = campaign->provenance.nfbench_version;
  info.completed = campaign->status == db::CampaignStatus::kCompleted;
  std::map<db::RowId, int> number_of;
  for (const db::TrialRow& row : store.trials(*campaign_id)) number_of[row.id] = row.index + 1;
  // The kinds an auditor follows; routine trial starts, finishes and gates are in --events.
  static const std::set<std::string> trail_kinds = {"estop", "abort", "pause", "resume", "fault", "retry", "operator"};
  for (const db::StoredEvent& e : store.events(*campaign_id)) {
    if (trail_kinds.count(e.event.kind) == 0) continue;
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
  out.report = computeReport(outcomes, out.plan.limits, info);
  for (const db::AllanCurveRecord& c : store.allanCurves(*campaign_id)) {
    for (const db::AllanPoint& p : c.points) out.allan.push_back({c.dataset, p.tau_s, p.adev, p.adev_lo, p.adev_hi});
  }
  return out;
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
