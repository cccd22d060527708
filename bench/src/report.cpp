#include "nf/bench/report.h"

#include "report_svg.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "nf/bench/output_text.h"
#include "nf/core/enum_names.h"
#include "nf/estimation/statistics.h"

namespace nf::bench {

using report_detail::allanSvg;
using report_detail::scatterSvg;

namespace report_detail {

std::string azimuthLabel(double az) {
  return fmt::format("{:g}", az);
}

std::string htmlText(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string name(est::Algorithm a) {
  return std::string(est::algorithmName(a));
}

}  // namespace report_detail

using report_detail::azimuthLabel;
using report_detail::htmlText;
using report_detail::name;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Azimuths come from the plan, so equal ones are bit-equal; the tolerance only absorbs a round
// trip through a text column of the database.
constexpr double kAzimuthToleranceDeg = 1e-6;
constexpr double kConfidence = 0.95;

const std::vector<OutcomeStatus> kStatuses = {OutcomeStatus::kCompleted, OutcomeStatus::kFailed,
                                              OutcomeStatus::kAborted, OutcomeStatus::kPending};

// Tables for people: fixed decimals, undefined values as a dash.
std::string cell(double v, int decimals = 4) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "\u2014";
}

ReportRow summarise(est::Algorithm algorithm, std::optional<double> azimuth,
                    const std::vector<const TrialOutcome*>& group, const AcceptanceLimits& limits) {
  ReportRow row;
  row.algorithm = algorithm;
  row.azimuth_deg = azimuth;
  double sum = 0.0, sum_sq = 0.0, max_abs = 0.0, reported = 0.0, predicted = 0.0, converge = 0.0;
  // A σ may be missing (NaN: e.g. no covariance prediction for a reprocessed trial); the means are
  // over the trials that have one, so one gap does not blank the whole row.
  int n_reported = 0, n_predicted = 0;
  for (const TrialOutcome* t : group) {
    if (t->status != OutcomeStatus::kCompleted) {
      ++row.n_not_completed;
      continue;
    }
    const double e = t->heading_error_deg;
    if (!std::isfinite(e)) {
      // No heading error (a NULL in a damaged database): failed, and outside the statistics, which
      // one NaN would blank, or one 0 would flatter.
      ++row.n_fail;
      continue;
    }
    ++row.n;
    sum += e;
    sum_sq += e * e;
    max_abs = std::max(max_abs, std::abs(e));
    if (std::isfinite(t->heading_sigma_deg)) {
      reported += t->heading_sigma_deg;
      ++n_reported;
    }
    if (std::isfinite(t->predicted_sigma_deg)) {
      predicted += t->predicted_sigma_deg;
      ++n_predicted;
    }
    if (t->converge_time_s) {
      ++row.n_converged;
      converge += *t->converge_time_s;
    }
    switch (judge(limits, e)) {
      case Verdict::kPass:
        ++row.n_pass;
        break;
      case Verdict::kMarginal:
        ++row.n_marginal;
        break;
      case Verdict::kFail:
        ++row.n_fail;
        break;
    }
  }
  const double n = row.n;
  if (row.n == 0) {
    row.rms_deg = row.rms_lo_deg = row.rms_hi_deg = row.mean_deg = row.std_deg = row.max_abs_deg = kNaN;
    row.reported_sigma_deg = row.predicted_sigma_deg = row.consistency = row.rms_over_predicted = kNaN;
  } else {
    row.rms_deg = std::sqrt(sum_sq / n);
    const est::Interval f = est::rmsConfidenceFactors(row.n, kConfidence);
    row.rms_lo_deg = row.rms_deg * f.lo;
    row.rms_hi_deg = row.rms_deg * f.hi;
    row.mean_deg = sum / n;
    if (row.n >= 2) {
      // Two-pass from the mean: the one-pass Σe² − n·mean² cancels badly when |mean| ≫ σ.
      double ss = 0.0;
      for (const TrialOutcome* t : group) {
        if (t->status == OutcomeStatus::kCompleted && std::isfinite(t->heading_error_deg))
          ss += (t->heading_error_deg - row.mean_deg) * (t->heading_error_deg - row.mean_deg);
      }
      row.std_deg = std::sqrt(ss / (n - 1.0));
    } else {
      row.std_deg = kNaN;
    }
    row.max_abs_deg = max_abs;
    row.reported_sigma_deg = n_reported > 0 ? reported / n_reported : kNaN;
    row.predicted_sigma_deg = n_predicted > 0 ? predicted / n_predicted : kNaN;
    row.consistency = row.reported_sigma_deg > 0.0 ? row.rms_deg / row.reported_sigma_deg : kNaN;
    row.rms_over_predicted = row.predicted_sigma_deg > 0.0 ? row.rms_deg / row.predicted_sigma_deg : kNaN;
  }
  row.mean_converge_time_s = row.n_converged > 0 ? converge / row.n_converged : kNaN;
  return row;
}

std::string referenceNote(const ReportInfo& info) {
  switch (info.reference) {
    case ReferenceSource::kTruth:
      return "Reference heading: truth (the simulated world's table heading).";
    case ReferenceSource::kSurveyed:
      return "Reference heading: surveyed" +
             (info.surveyed_heading_deg ? " (" + fmt::format("{:.4f}", *info.surveyed_heading_deg) + " deg)"
                                        : std::string()) +
             ".";
    case ReferenceSource::kMeanOfTrials:
      return "Reference heading: the mean of the campaign's trials (as in the paper): errors show scatter, not "
             "absolute accuracy.";
  }
  return "Reference heading: unknown.";
}

}  // namespace

std::string unitUnderTestNote(const ReportInfo& info) {
  const UnitUnderTest& u = info.unit_under_test;
  std::string note;
  if (!u.model.empty() || !u.serial.empty()) {
    note = "Unit under test: " + (u.model.empty() ? std::string("model not given") : u.model) + ", serial " +
           (u.serial.empty() ? std::string("not given") : u.serial) + ".";
  }
  if (!info.operator_name.empty())
    note += (note.empty() ? "" : " ") + std::string("Operator: ") + info.operator_name + ".";
  return note;
}

namespace {

std::string statusOf(const Report& report, const TrialOutcome& t) {
  const auto v = report.verdicts.find(t.index);
  return v == report.verdicts.end() ? "" : std::string(verdictName(v->second));
}

// --- Markdown / HTML tables share one description: header cells and rows of cells. ---

using Table = ReportTable;

Table matrixTable(const Report& report, double ReportRow::*field) {
  Table t;
  t.header.emplace_back("algorithm");
  t.numeric.push_back(false);
  for (double az : report.azimuths_deg) {
    t.header.emplace_back(azimuthLabel(az) + "\u00b0");
    t.numeric.push_back(true);
  }
  t.header.emplace_back("all");
  t.numeric.push_back(true);
  for (est::Algorithm a : report.algorithms) {
    std::vector<std::string> row{name(a)};
    for (double az : report.azimuths_deg) {
      const ReportRow* r = findRow(report, a, az);
      row.push_back(r ? cell(r->*field) : "\u2014");
    }
    const ReportRow* all = findRow(report, a, std::nullopt);
    row.push_back(all ? cell(all->*field) : "\u2014");
    t.rows.push_back(row);
  }
  return t;
}

Table statsTable(const Report& report) {
  Table t;
  t.header = {"algorithm",
              "azimuth",
              "n",
              "RMS",
              "RMS 95 % lo",
              "RMS 95 % hi",
              "mean",
              "σ",
              "max |e|",
              "mean reported σ",
              "mean predicted σ",
              "RMS / reported σ",
              "RMS / predicted σ",
              "pass",
              "marginal",
              "fail",
              "not completed",
              "converged",
              "mean converge time [s]"};
  t.numeric.assign(t.header.size(), true);
  t.numeric[0] = t.numeric[1] = false;
  for (const ReportRow& r : report.rows) {
    t.rows.push_back({name(r.algorithm), r.azimuth_deg ? azimuthLabel(*r.azimuth_deg) + "\u00b0" : "all",
                      std::to_string(r.n), cell(r.rms_deg), cell(r.rms_lo_deg), cell(r.rms_hi_deg), cell(r.mean_deg),
                      cell(r.std_deg), cell(r.max_abs_deg), cell(r.reported_sigma_deg), cell(r.predicted_sigma_deg),
                      cell(r.consistency, 2), cell(r.rms_over_predicted, 2), std::to_string(r.n_pass),
                      std::to_string(r.n_marginal), std::to_string(r.n_fail), std::to_string(r.n_not_completed),
                      std::to_string(r.n_converged), cell(r.mean_converge_time_s, 1)});
  }
  return t;
}

// Numbered from 1 in run order, as the desktop app's queue numbers them; the database's own trial
// id is the last column, for a query.
Table trialsTable(const Report& report) {
  Table t;
  t.header = {"#",         "algorithm", "azimuth",    "repeat",      "status",       "attempts", "final heading",
              "reference", "error",     "reported σ", "predicted σ", "converge [s]", "verdict",  "trial id"};
  t.numeric = {true, false, true, true, false, true, true, true, true, true, true, true, false, false};
  for (const TrialOutcome& o : report.trials) {
    const bool done = o.status == OutcomeStatus::kCompleted;
    const auto num = [&](double v) { return done ? cell(v) : std::string("\u2014"); };
    t.rows.push_back({std::to_string(o.index + 1), name(o.algorithm), azimuthLabel(o.azimuth_deg) + "\u00b0",
                      std::to_string(o.repeat + 1), std::string(outcomeStatusName(o.status)),
                      o.attempts > 0 ? std::to_string(o.attempts) : std::string("\u2014"), num(o.final_heading_deg),
                      num(o.reference_heading_deg), num(o.heading_error_deg), num(o.heading_sigma_deg),
                      num(o.predicted_sigma_deg),
                      done && o.converge_time_s ? cell(*o.converge_time_s, 1) : std::string("\u2014"),
                      done ? statusOf(report, o) : std::string("\u2014"), o.trial_id});
  }
  return t;
}

Table trailTable(const Report& report) {
  Table t;
  t.header = {"time (UTC)", "trial", "kind", "event"};
  t.numeric = {false, true, false, false};
  for (const ReportInfo::TrailEvent& e : report.info.trail) {
    t.rows.push_back(
        {e.time_utc, e.trial_number > 0 ? std::to_string(e.trial_number) : std::string("\u2014"), e.kind, e.message});
  }
  return t;
}

// The verdict banner, in a stored campaign's reports only: outcomes without a store have no
// campaign whose completion it could state.
std::optional<std::string> verdictBanner(const Report& report) {
  if (!report.info.campaign_id || !report.info.completed) return std::nullopt;
  return campaignVerdictLine(campaignVerdict(report, *report.info.completed), *report.info.campaign_id);
}

std::string markdownTable(const Table& t) {
  std::ostringstream out;
  out << "|";
  for (const std::string& h : t.header) out << " " << markdownText(h) << " |";
  out << "\n|";
  for (bool n : t.numeric) out << (n ? "---:|" : "---|");
  out << "\n";
  for (const auto& row : t.rows) {
    out << "|";
    for (const std::string& c : row) out << " " << markdownText(c) << " |";
    out << "\n";
  }
  return out.str();
}

std::string htmlTable(const Table& t) {
  std::ostringstream out;
  out << "<table>\n<thead><tr>";
  for (const std::string& h : t.header) out << "<th>" << htmlText(h) << "</th>";
  out << "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    out << "<tr>";
    for (std::size_t i = 0; i < row.size(); ++i) {
      out << (i < t.numeric.size() && t.numeric[i] ? "<td class=\"num\">" : "<td>") << htmlText(row[i]) << "</td>";
    }
    out << "</tr>\n";
  }
  out << "</tbody>\n</table>\n";
  return out.str();
}

}  // namespace

Table timingTable(const Report& report) {
  Table t;
  t.header = {"#",      "algorithm",       "method",  "poll round trip [ms]", "jitter [ms]",      "p99 [ms]",
              "spikes", "IMU clock [ppm]", "resyncs", "angle residual [deg]", "timing cost [deg]"};
  t.numeric = {true, false, false, true, true, true, true, true, true, true, true};
  const auto opt = [](const std::optional<double>& v, int digits) {
    return v ? cell(*v, digits) : std::string("\u2014");
  };
  for (const TrialOutcome& o : report.trials) {
    const db::TimingColumns& c = o.timing;
    if (c.method.empty() || c.method == "latch") continue;
    t.rows.push_back({std::to_string(o.index + 1), name(o.algorithm), c.method, opt(c.poll_rtt_median_ms, 1),
                      opt(c.poll_rtt_jitter_ms, 1), opt(c.poll_rtt_p99_ms, 1),
                      c.poll_spikes ? std::to_string(*c.poll_spikes) : std::string("\u2014"), opt(c.imu_clock_ppm, 1),
                      c.imu_clock_resyncs ? std::to_string(*c.imu_clock_resyncs) : std::string("\u2014"),
                      opt(c.angle_residual_deg, 4), opt(c.timing_cost_deg, 4)});
  }
  return t;
}

constexpr EnumNames<OutcomeStatus, 4> kOutcomeStatusNames = {{{OutcomeStatus::kCompleted, "completed"},
                                                              {OutcomeStatus::kFailed, "failed"},
                                                              {OutcomeStatus::kAborted, "aborted"},
                                                              {OutcomeStatus::kPending, "pending"}}};
static_assert(namesAreUnique(kOutcomeStatusNames));

std::string_view outcomeStatusName(OutcomeStatus status) {
  return nameOf(kOutcomeStatusNames, status);
}

std::optional<OutcomeStatus> outcomeStatusFromName(std::string_view name) {
  return fromName(kOutcomeStatusNames, name);
}

ReportInfo reportInfoFromPlan(const CampaignPlan& plan) {
  ReportInfo info;
  info.campaign_name = plan.name;
  info.reference = plan.bench.reference;
  info.surveyed_heading_deg = plan.bench.surveyed_heading_deg;
  info.converge_threshold_deg = plan.converge_threshold_deg;
  info.unit_under_test = plan.unit_under_test;
  info.operator_name = plan.operator_name;
  return info;
}

Report computeReport(const std::vector<TrialOutcome>& outcomes,
                     const std::map<est::Algorithm, AcceptanceLimits>& limits, const ReportInfo& info) {
  Report report;
  report.info = info;
  report.trials = outcomes;
  std::stable_sort(report.trials.begin(), report.trials.end(),
                   [](const TrialOutcome& a, const TrialOutcome& b) { return a.index < b.index; });

  const auto azimuth_key = [&](double az) -> double {
    for (double known : report.azimuths_deg) {
      if (std::abs(known - az) <= kAzimuthToleranceDeg) return known;
    }
    report.azimuths_deg.push_back(az);
    return az;
  };
  std::vector<double> key_of(report.trials.size());
  for (std::size_t i = 0; i < report.trials.size(); ++i) key_of[i] = azimuth_key(report.trials[i].azimuth_deg);
  std::sort(report.azimuths_deg.begin(), report.azimuths_deg.end());

  for (est::Algorithm a : est::kAllAlgorithms) {
    const bool seen = std::any_of(report.trials.begin(), report.trials.end(),
                                  [&](const TrialOutcome& t) { return t.algorithm == a; });
    if (!seen) continue;
    report.algorithms.push_back(a);
    const auto found = limits.find(a);
    report.limits[a] = found != limits.end() ? found->second : defaultLimits(a);
  }

  for (std::size_t i = 0; i < report.trials.size(); ++i) {
    const TrialOutcome& t = report.trials[i];
    if (t.status == OutcomeStatus::kCompleted)
      report.verdicts[t.index] = judge(report.limits.at(t.algorithm), t.heading_error_deg);
  }

  for (est::Algorithm a : report.algorithms) {
    std::vector<const TrialOutcome*> all;
    for (double az : report.azimuths_deg) {
      std::vector<const TrialOutcome*> group;
      for (std::size_t i = 0; i < report.trials.size(); ++i) {
        if (report.trials[i].algorithm == a && key_of[i] == az) group.push_back(&report.trials[i]);
      }
      if (group.empty()) continue;
      report.rows.push_back(summarise(a, az, group, report.limits.at(a)));
      all.insert(all.end(), group.begin(), group.end());
    }
    report.rows.push_back(summarise(a, std::nullopt, all, report.limits.at(a)));
  }
  return report;
}

const ReportRow* findRow(const Report& report, est::Algorithm algorithm, std::optional<double> azimuth_deg) {
  for (const ReportRow& r : report.rows) {
    if (r.algorithm != algorithm || r.azimuth_deg.has_value() != azimuth_deg.has_value()) continue;
    if (!azimuth_deg || std::abs(*r.azimuth_deg - *azimuth_deg) <= kAzimuthToleranceDeg) return &r;
  }
  return nullptr;
}

std::string csvSummaryHeader() {
  return "algorithm,azimuth_deg,n,rms_deg,rms_lo_deg,rms_hi_deg,mean_deg,std_deg,max_abs_deg,predicted_sigma_deg,"
         "reported_sigma_deg,consistency,n_pass,n_marginal,n_fail,n_not_completed,n_converged,mean_converge_time_s,"
         "rms_over_predicted,uut_model,uut_serial,operator,campaign_verdict";
}

std::vector<std::string> csvSummaryRows(const Report& report) {
  const std::string unit = csvField(report.info.unit_under_test.model) + "," +
                           csvField(report.info.unit_under_test.serial) + "," + csvField(report.info.operator_name);
  // The banner's word on every row (the counts are the rows' own n_pass ... columns), as the unit
  // is: concatenated tables still say each campaign's verdict. Empty outside a stored campaign.
  const std::string verdict =
      report.info.campaign_id && report.info.completed ? campaignVerdict(report, *report.info.completed).word : "";
  std::vector<std::string> rows;
  for (const ReportRow& r : report.rows) {
    std::ostringstream out;
    out << name(r.algorithm) << "," << (r.azimuth_deg ? csvNumber(*r.azimuth_deg) : std::string("all")) << "," << r.n
        << "," << csvNumber(r.rms_deg) << "," << csvNumber(r.rms_lo_deg) << "," << csvNumber(r.rms_hi_deg) << ","
        << csvNumber(r.mean_deg) << "," << csvNumber(r.std_deg) << "," << csvNumber(r.max_abs_deg) << ","
        << csvNumber(r.predicted_sigma_deg) << "," << csvNumber(r.reported_sigma_deg) << "," << csvNumber(r.consistency)
        << "," << r.n_pass << "," << r.n_marginal << "," << r.n_fail << "," << r.n_not_completed << "," << r.n_converged
        << "," << csvNumber(r.mean_converge_time_s) << "," << csvNumber(r.rms_over_predicted) << "," << unit << ","
        << verdict;
    rows.push_back(out.str());
  }
  return rows;
}

std::string formatCsv(const Report& report) {
  std::string out = csvSummaryHeader() + "\n";
  for (const std::string& row : csvSummaryRows(report)) out += row + "\n";
  return out;
}

// Numbered as the desktop app's queue and Results tab number them (trial and repeat from 1), with
// the attempts; the database's own trial id last, under its own name, for a query or `reprocess`.
std::string formatTrialsCsv(const Report& report) {
  std::ostringstream out;
  out << "trial,algorithm,azimuth_deg,repeat,status,attempts,final_heading_deg,reference_heading_deg,"
         "heading_error_deg,heading_sigma_deg,predicted_sigma_deg,converge_time_s,verdict,db_trial_id\n";
  for (const TrialOutcome& t : report.trials) {
    const bool done = t.status == OutcomeStatus::kCompleted;
    const auto num = [&](double v) { return done ? csvNumber(v) : std::string(); };
    out << t.index + 1 << "," << name(t.algorithm) << "," << csvNumber(t.azimuth_deg) << "," << t.repeat + 1 << ","
        << outcomeStatusName(t.status) << "," << (t.attempts > 0 ? std::to_string(t.attempts) : std::string()) << ","
        << num(t.final_heading_deg) << "," << num(t.reference_heading_deg) << "," << num(t.heading_error_deg) << ","
        << num(t.heading_sigma_deg) << "," << num(t.predicted_sigma_deg) << ","
        << (done && t.converge_time_s ? csvNumber(*t.converge_time_s) : "") << "," << (done ? statusOf(report, t) : "")
        << "," << csvField(t.trial_id) << "\n";
  }
  return out.str();
}

CampaignVerdict campaignVerdict(const Report& report, bool completed) {
  CampaignVerdict v;
  for (const auto& [index, verdict] : report.verdicts) {
    if (verdict == Verdict::kPass) ++v.pass;
    if (verdict == Verdict::kMarginal) ++v.marginal;
    if (verdict == Verdict::kFail) ++v.fail;
  }
  v.without_result = static_cast<int>(report.trials.size()) - v.pass - v.marginal - v.fail;
  v.word = !completed ? "STOPPED" : v.fail > 0 ? "FAIL" : v.marginal > 0 ? "MARGINAL" : "PASS";
  return v;
}

std::string campaignVerdictHead(const CampaignVerdict& v, long long campaign_id) {
  return fmt::format("Campaign {}: {}", campaign_id, v.word);
}

std::string campaignVerdictCounts(const CampaignVerdict& v) {
  return fmt::format("{} pass, {} marginal, {} fail{}", v.pass, v.marginal, v.fail,
                     v.without_result > 0 ? fmt::format(", {} without a result", v.without_result) : "");
}

std::string campaignVerdictLine(const CampaignVerdict& v, long long campaign_id) {
  return campaignVerdictHead(v, campaign_id) + " \u2014 " + campaignVerdictCounts(v);
}

std::string formatMarkdown(const Report& report) {
  std::ostringstream out;
  out << "# Campaign report"
      << (report.info.campaign_name.empty() ? "" : ": " + markdownText(report.info.campaign_name)) << "\n\n";
  if (const auto banner = verdictBanner(report)) out << "**" << markdownText(*banner) << "**\n\n";
  if (const std::string unit = unitUnderTestNote(report.info); !unit.empty()) out << markdownText(unit) << "\n\n";
  if (!report.info.nfbench_version.empty()) {
    out << markdownText("Recorded by nfbench " + report.info.nfbench_version + ".") << "\n\n";
  }
  out << referenceNote(report.info) << " Errors are final heading minus reference, in degrees; RMS intervals are "
      << "95 % χ² intervals (n degrees of freedom); σ is the sample standard deviation (n − 1). Converged: the "
      << "error stays within " << fmt::format("{:g}", report.info.converge_threshold_deg) << " deg.\n\n";
  out << "## RMS heading error [deg]\n\n" << markdownTable(matrixTable(report, &ReportRow::rms_deg)) << "\n";
  out << "## Mean heading error [deg]\n\n" << markdownTable(matrixTable(report, &ReportRow::mean_deg)) << "\n";
  out << "## Statistics [deg]\n\n" << markdownTable(statsTable(report)) << "\n";
  out << "## Trials\n\n" << markdownTable(trialsTable(report));
  if (const Table timing = timingTable(report); !timing.rows.empty()) {
    out << "\n## Timing without a latch\n\n" << markdownTable(timing);
  }
  if (!report.info.trail.empty()) out << "\n## Event trail\n\n" << markdownTable(trailTable(report));
  return out.str();
}

std::string formatHtml(const Report& report, const std::vector<AllanCurveRow>& allan) {
  const std::string title =
      "Campaign report" + (report.info.campaign_name.empty() ? "" : ": " + report.info.campaign_name);
  std::ostringstream out;
  out << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" << htmlText(title)
      << "</title>\n<style>\n"
      << "body{font-family:sans-serif;margin:2em;color:#222}\n"
      << "table{border-collapse:collapse;margin:0.5em 0 1.5em}\n"
      << "th,td{border:1px solid #bbb;padding:0.2em 0.5em}\nth{background:#eee}\ntd.num{text-align:right}\n"
      << "svg{font-size:12px;font-family:sans-serif}\n"
      << "</style>\n</head>\n<body>\n";
  out << "<h1>" << htmlText(title) << "</h1>\n";
  if (const auto banner = verdictBanner(report)) out << "<p class=\"verdict\"><b>" << htmlText(*banner) << "</b></p>\n";
  if (const std::string unit = unitUnderTestNote(report.info); !unit.empty()) {
    out << "<p class=\"unit\">" << htmlText(unit) << "</p>\n";
  }
  if (!report.info.nfbench_version.empty()) {
    out << "<p class=\"provenance\">" << htmlText("Recorded by nfbench " + report.info.nfbench_version + ".")
        << "</p>\n";
  }
  out << "<p class=\"note\">" << htmlText(referenceNote(report.info))
      << " Errors are final heading minus reference, in degrees; RMS intervals are 95 % χ² intervals (n degrees of "
         "freedom); σ is the sample standard deviation (n − 1).</p>\n";
  out << "<h2>RMS heading error [deg]</h2>\n" << htmlTable(matrixTable(report, &ReportRow::rms_deg));
  out << "<h2>Mean heading error [deg]</h2>\n" << htmlTable(matrixTable(report, &ReportRow::mean_deg));
  out << "<h2>Heading error against azimuth</h2>\n";
  for (est::Algorithm a : report.algorithms) out << scatterSvg(report, a);
  out << "<h2>Statistics [deg]</h2>\n" << htmlTable(statsTable(report));
  out << "<h2>Trials</h2>\n" << htmlTable(trialsTable(report));
  if (const Table timing = timingTable(report); !timing.rows.empty()) {
    out << "<h2>Timing without a latch</h2>\n" << htmlTable(timing);
  }
  if (!report.info.trail.empty()) out << "<h2>Event trail</h2>\n" << htmlTable(trailTable(report));
  if (!allan.empty()) {
    std::vector<std::string> datasets;
    for (const AllanCurveRow& r : allan) {
      if (std::find(datasets.begin(), datasets.end(), r.dataset) == datasets.end()) datasets.push_back(r.dataset);
    }
    out << "<h2>Allan deviation of the equivalent east gyro</h2>\n" << allanSvg(allan, datasets);
    Table t;
    t.header = {"dataset", "τ [s]", "ADEV [deg/h]", "lo", "hi"};
    t.numeric = {false, true, true, true, true};
    for (const std::string& d : datasets) {
      for (const AllanCurveRow& r : allan) {
        if (r.dataset == d) {
          t.rows.push_back({d, fmt::format("{:g}", r.tau_s), fmt::format("{:.4g}", r.adev), fmt::format("{:.4g}", r.lo),
                            fmt::format("{:.4g}", r.hi)});
        }
      }
    }
    out << htmlTable(t);
  }
  out << "</body>\n</html>\n";
  return out.str();
}

namespace {
std::string eventIndex(const db::StoredEvent& e, const std::map<db::RowId, int>& trial_index) {
  if (!e.trial_id) return "";
  const auto it = trial_index.find(*e.trial_id);
  return it == trial_index.end() ? "" : std::to_string(it->second + 1);
}
}  // namespace

std::string formatEventsCsv(const std::vector<db::StoredEvent>& events, const std::map<db::RowId, int>& trial_index) {
  std::ostringstream out;
  out << "time_utc,trial,kind,message\n";
  for (const db::StoredEvent& e : events) {
    out << csvField(e.event.time_utc) << "," << eventIndex(e, trial_index) << "," << csvField(e.event.kind) << ","
        << csvField(e.event.message) << "\n";
  }
  return out.str();
}

std::string formatEventsMarkdown(const std::vector<db::StoredEvent>& events,
                                 const std::map<db::RowId, int>& trial_index) {
  std::ostringstream out;
  out << "| time (UTC) | trial | kind | message |\n|---|---:|---|---|\n";
  for (const db::StoredEvent& e : events) {
    out << "| " << markdownText(e.event.time_utc) << " | " << eventIndex(e, trial_index) << " | "
        << markdownText(e.event.kind) << " | " << markdownText(e.event.message) << " |\n";
  }
  return out.str();
}

}  // namespace nf::bench
