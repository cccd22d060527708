#include "nf/bench/report.h"

#include <gtest/gtest.h>
#include <cstdlib>

#include <cmath>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace nf::bench {
namespace {

using est::Algorithm;

// χ² quantile for an even number of degrees of freedom from the closed-form survival function
// Q(x; 2m) = exp(−x/2) Σ_{j<m} (x/2)^j / j!, solved by bisection: independent of statistics.cpp.
double chiSquareQuantileEven(double p, int k) {
  const auto cdf = [k](double x) {
    double term = 1.0, sum = 0.0;
    for (int j = 0; j < k / 2; ++j) {
      sum += term;
      term *= (x / 2.0) / (j + 1);
    }
    return 1.0 - std::exp(-x / 2.0) * sum;
  };
  double lo = 0.0, hi = 1000.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

TrialOutcome completed(int index, Algorithm a, double az, int repeat, double error, double reported = 0.1,
                       double predicted = 0.2, std::optional<double> converge = std::nullopt) {
  TrialOutcome t;
  t.trial_id = "t" + std::to_string(index);
  t.index = index;
  t.algorithm = a;
  t.azimuth_deg = az;
  t.repeat = repeat;
  t.status = OutcomeStatus::kCompleted;
  t.heading_error_deg = error;
  t.heading_sigma_deg = reported;
  t.predicted_sigma_deg = predicted;
  t.converge_time_s = converge;
  t.reference_heading_deg = 100.0;
  t.final_heading_deg = 100.0 + error;
  return t;
}

TrialOutcome notCompleted(int index, Algorithm a, double az, OutcomeStatus status) {
  TrialOutcome t;
  t.trial_id = "t" + std::to_string(index);
  t.index = index;
  t.algorithm = a;
  t.azimuth_deg = az;
  t.status = status;
  t.heading_error_deg = 99.0;  // must not enter any statistic
  return t;
}

// fixed: az 0 {0.3, -0.1}, az 60 {0.2, 0.4, -0.3, 0.1} + one failed; continuous: az 0 {0.05};
// continuous-ext: az 60 only an aborted trial. Given out of index order on purpose.
std::vector<TrialOutcome> sample() {
  return {
      completed(3, Algorithm::kFixed, 60.0, 0, 0.2, 0.1, 0.2, 120.0),
      completed(0, Algorithm::kFixed, 0.0, 0, 0.3, 0.1, 0.2, 100.0),
      completed(1, Algorithm::kFixed, 0.0, 1, -0.1, 0.1, 0.2),
      completed(4, Algorithm::kFixed, 60.0, 1, 0.4, 0.1, std::nan("")),
      completed(5, Algorithm::kFixed, 60.0, 2, -0.3, 0.1, 0.4, 200.0),
      completed(6, Algorithm::kFixed, 60.0 + 1e-9, 3, 0.1, 0.1, 0.2),  // same azimuth after a text round trip
      notCompleted(7, Algorithm::kFixed, 60.0, OutcomeStatus::kFailed),
      completed(2, Algorithm::kContinuous, 0.0, 0, 0.05, 0.02, 0.03, 50.0),
      notCompleted(8, Algorithm::kContinuousExt, 60.0, OutcomeStatus::kAborted),
  };
}

const std::map<Algorithm, AcceptanceLimits> kLimits = {{Algorithm::kFixed, {0.25, 0.35}}};

Report sampleReport() {
  ReportInfo info;
  info.campaign_name = "bench <A> & \"B\"";
  info.reference = ReferenceSource::kSurveyed;
  info.surveyed_heading_deg = 123.45;
  return computeReport(sample(), kLimits, info);
}

void expectStats(const ReportRow& row, const std::vector<double>& e) {
  const int n = static_cast<int>(e.size());
  double ss = 0, sum = 0, mx = 0;
  for (double x : e) {
    ss += x * x;
    sum += x;
    mx = std::max(mx, std::abs(x));
  }
  const double rms = std::sqrt(ss / n);
  const double mean = sum / n;
  double dev = 0;
  for (double x : e) dev += (x - mean) * (x - mean);
  ASSERT_EQ(row.n, n);
  EXPECT_NEAR(row.rms_deg, rms, 1e-15);
  EXPECT_NEAR(row.mean_deg, mean, 1e-15);
  EXPECT_NEAR(row.std_deg, std::sqrt(dev / (n - 1)), 1e-15);
  EXPECT_EQ(row.max_abs_deg, mx);
  // RMS·sqrt(n / χ²_{0.975, n}) and RMS·sqrt(n / χ²_{0.025, n}).
  EXPECT_NEAR(row.rms_lo_deg, rms * std::sqrt(n / chiSquareQuantileEven(0.975, n)), 1e-9 * rms);
  EXPECT_NEAR(row.rms_hi_deg, rms * std::sqrt(n / chiSquareQuantileEven(0.025, n)), 1e-9 * rms);
}

TEST(Report, StatisticsMatchClosedForms) {
  const Report r = sampleReport();
  EXPECT_EQ(r.azimuths_deg, (std::vector<double>{0.0, 60.0}));
  EXPECT_EQ(r.algorithms,
            (std::vector<Algorithm>{Algorithm::kFixed, Algorithm::kContinuous, Algorithm::kContinuousExt}));

  const ReportRow* f0 = findRow(r, Algorithm::kFixed, 0.0);
  ASSERT_NE(f0, nullptr);
  expectStats(*f0, {0.3, -0.1});
  // Spelled out for n = 2: χ²₂ quantile is −2 ln(1 − p).
  EXPECT_NEAR(f0->rms_deg, std::sqrt(0.05), 1e-15);
  EXPECT_NEAR(f0->std_deg, std::sqrt(0.08), 1e-15);
  EXPECT_NEAR(f0->rms_lo_deg, std::sqrt(0.05) * std::sqrt(2.0 / (-2.0 * std::log(0.025))), 1e-12);
  EXPECT_NEAR(f0->rms_hi_deg, std::sqrt(0.05) * std::sqrt(2.0 / (-2.0 * std::log(0.975))), 1e-12);

  const ReportRow* f60 = findRow(r, Algorithm::kFixed, 60.0);
  ASSERT_NE(f60, nullptr);
  expectStats(*f60, {0.2, 0.4, -0.3, 0.1});
  EXPECT_EQ(f60->n_not_completed, 1);
  EXPECT_NEAR(f60->predicted_sigma_deg, (0.2 + 0.4 + 0.2) / 3.0, 1e-15);  // the NaN one is left out

  const ReportRow* fall = findRow(r, Algorithm::kFixed, std::nullopt);
  ASSERT_NE(fall, nullptr);
  expectStats(*fall, {0.3, -0.1, 0.2, 0.4, -0.3, 0.1});
  EXPECT_EQ(fall->n_not_completed, 1);
  EXPECT_NEAR(fall->reported_sigma_deg, 0.1, 1e-15);
  EXPECT_NEAR(fall->consistency, fall->rms_deg / 0.1, 1e-12);
  EXPECT_GT(fall->consistency, 2.0);  // errors of ~0.27 deg against a reported 0.1: shown as optimistic
  EXPECT_NEAR(fall->rms_over_predicted, fall->rms_deg / ((0.2 + 0.2 + 0.2 + 0.4 + 0.2) / 5.0), 1e-12);
  // Limits 0.25 / 0.35: pass {-0.1, 0.2, 0.1}, marginal {0.3, -0.3}, fail {0.4}.
  EXPECT_EQ(fall->n_pass, 3);
  EXPECT_EQ(fall->n_marginal, 2);
  EXPECT_EQ(fall->n_fail, 1);
  EXPECT_EQ(fall->n_converged, 3);
  EXPECT_NEAR(fall->mean_converge_time_s, (100.0 + 120.0 + 200.0) / 3.0, 1e-12);

  // One trial: RMS = |e|, std undefined; the default limits of continuous apply (0.2 / 0.3).
  const ReportRow* c0 = findRow(r, Algorithm::kContinuous, 0.0);
  ASSERT_NE(c0, nullptr);
  EXPECT_EQ(c0->n, 1);
  EXPECT_NEAR(c0->rms_deg, 0.05, 1e-15);
  EXPECT_TRUE(std::isnan(c0->std_deg));
  EXPECT_EQ(c0->n_pass, 1);
  EXPECT_EQ(r.limits.at(Algorithm::kContinuous), defaultLimits(Algorithm::kContinuous));
  EXPECT_EQ(findRow(r, Algorithm::kContinuous, 60.0), nullptr);  // never run there

  // Only an aborted trial: a row with n = 0 and undefined statistics.
  const ReportRow* x60 = findRow(r, Algorithm::kContinuousExt, 60.0);
  ASSERT_NE(x60, nullptr);
  EXPECT_EQ(x60->n, 0);
  EXPECT_EQ(x60->n_not_completed, 1);
  EXPECT_TRUE(std::isnan(x60->rms_deg));

  // Rows: per algorithm its azimuths ascending, then "all".
  ASSERT_EQ(r.rows.size(), 3u + 2u + 2u);
  EXPECT_FALSE(r.rows[2].azimuth_deg.has_value());
  EXPECT_EQ(r.rows[3].algorithm, Algorithm::kContinuous);

  // Trials sorted by index, verdicts for completed trials only.
  for (std::size_t i = 0; i < r.trials.size(); ++i) EXPECT_EQ(r.trials[i].index, static_cast<int>(i));
  EXPECT_EQ(r.verdicts.at(4), Verdict::kFail);
  EXPECT_EQ(r.verdicts.at(0), Verdict::kMarginal);
  EXPECT_EQ(r.verdicts.count(7), 0u);
}

TEST(Report, LargeMeanDoesNotLoseTheStandardDeviation) {
  // A constant 1000 deg offset with ±1e-6 scatter: a one-pass formula would cancel to noise.
  std::vector<TrialOutcome> o;
  const double e[] = {1000.000001, 999.999999, 1000.000001, 999.999999};
  for (int i = 0; i < 4; ++i) o.push_back(completed(i, Algorithm::kFixed, 0.0, i, e[i]));
  const Report r = computeReport(o, {});
  EXPECT_NEAR(findRow(r, Algorithm::kFixed, 0.0)->std_deg, std::sqrt(4e-12 / 3.0), 1e-12);
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, sep)) out.push_back(field);
  if (!line.empty() && line.back() == sep) out.emplace_back();
  return out;
}

TEST(Report, CsvHasTheArchitectureHeaderThenRowsWithAllForOverall) {
  const Report r = sampleReport();
  const auto csv = lines(formatCsv(r));
  ASSERT_FALSE(csv.empty());
  const std::string contract =
      "algorithm,azimuth_deg,n,rms_deg,rms_lo_deg,rms_hi_deg,mean_deg,std_deg,max_abs_deg,predicted_sigma_deg";
  EXPECT_EQ(csv[0].substr(0, contract.size() + 1), contract + ",");
  EXPECT_EQ(csv[0], contract +
                        ",reported_sigma_deg,consistency,n_pass,n_marginal,n_fail,n_not_completed,n_converged,"
                        "mean_converge_time_s,rms_over_predicted,uut_model,uut_serial,operator,"
                        "campaign_verdict");  // the documented extras, in order
  EXPECT_EQ(csv.size(), r.rows.size() + 1);
  const std::size_t columns = split(csv[0], ',').size();
  for (const std::string& line : csv) EXPECT_EQ(split(line, ',').size(), columns) << line;

  const auto overall = split(csv[3], ',');  // fixed: 0, 60, all
  EXPECT_EQ(overall[0], "fixed");
  EXPECT_EQ(overall[1], "all");
  EXPECT_EQ(overall[2], "6");
  const ReportRow* fall = findRow(r, Algorithm::kFixed, std::nullopt);
  EXPECT_NEAR(std::stod(overall[3]), fall->rms_deg, 1e-8);
  EXPECT_NEAR(std::stod(overall[4]), fall->rms_lo_deg, 1e-8);
  EXPECT_NEAR(std::stod(overall[5]), fall->rms_hi_deg, 1e-8);
  EXPECT_NEAR(std::stod(overall[9]), fall->predicted_sigma_deg, 1e-8);

  const auto first = split(csv[1], ',');
  EXPECT_EQ(first[1], "0");
  const auto single = split(csv[4], ',');  // continuous at 0: n = 1, std empty (undefined, not 0)
  EXPECT_EQ(single[0], "continuous");
  EXPECT_EQ(single[7], "");
  const auto aborted = split(csv[6], ',');  // continuous-ext at 60: nothing completed
  EXPECT_EQ(aborted[2], "0");
  EXPECT_EQ(aborted[3], "");
}

// The per-trial CSV numbers trials and repeats as the desktop app's queue and Results tab do (from
// 1), gives each trial's attempts, and keeps the database id last under its own name.
TEST(Report, TrialsCsvNumbersAsTheScreenQuotesIdsAndLeavesUnfinishedValuesEmpty) {
  std::vector<TrialOutcome> o = sample();
  o[1].trial_id = "run \"a\", 1";
  o[1].attempts = 2;
  o[6].attempts = 3;  // index 7, failed after all its attempts
  const Report r = computeReport(o, kLimits);
  const auto csv = lines(formatTrialsCsv(r));
  EXPECT_EQ(csv[0],
            "trial,algorithm,azimuth_deg,repeat,status,attempts,final_heading_deg,reference_heading_deg,"
            "heading_error_deg,heading_sigma_deg,predicted_sigma_deg,converge_time_s,verdict,db_trial_id");
  ASSERT_EQ(csv.size(), 10u);
  EXPECT_EQ(csv[1], "1,fixed,0,1,completed,2,100.3,100,0.3,0.1,0.2,100,marginal,\"run \"\"a\"\", 1\"");
  EXPECT_EQ(csv[8], "8,fixed,60,1,failed,3,,,,,,,,t7");
  EXPECT_EQ(csv[9], "9,continuous-ext,60,1,aborted,,,,,,,,,t8");  // never started: no attempts
  // Each row's trial is the one the Markdown table (and the screen) gives the same trial.
  for (std::size_t i = 0; i < r.trials.size(); ++i) {
    const auto row = split(csv[i + 1], ',');
    EXPECT_EQ(row[0], std::to_string(r.trials[i].index + 1));
    EXPECT_EQ(row[3], std::to_string(r.trials[i].repeat + 1));
  }
}

// A stored campaign's CSV summary rows carry its verdict banner's word; rows of outcomes without a
// stored campaign leave it empty.
TEST(Report, CsvSummaryRowsCarryTheStoredCampaignsVerdict) {
  ReportInfo info;
  info.campaign_id = 4;
  info.completed = true;
  const Report done = computeReport(sample(), kLimits, info);
  const CampaignVerdict v = campaignVerdict(done, true);
  ASSERT_EQ(v.word, "FAIL");  // sample() has errors beyond 0.35 deg
  for (const std::string& row : csvSummaryRows(done)) EXPECT_EQ(row.substr(row.rfind(',') + 1), "FAIL") << row;
  info.completed = false;
  for (const std::string& row : csvSummaryRows(computeReport(sample(), kLimits, info))) {
    EXPECT_EQ(row.substr(row.rfind(',') + 1), "STOPPED") << row;
  }
  for (const std::string& row : csvSummaryRows(computeReport(sample(), kLimits))) EXPECT_EQ(row.back(), ',') << row;
}

TEST(Report, TrialsCsvNumbersReadBackAsTheSameDouble) {
  std::vector<TrialOutcome> o = sample();
  // Neither has a short decimal form: a 10- or 15-digit writer would lose their last bits.
  o[1].heading_error_deg = 1.0 / 3.0;  // o[1] is index 0, the CSV's first row
  o[1].heading_sigma_deg = 0.1 + 0.2;
  const auto csv = lines(formatTrialsCsv(computeReport(o, kLimits)));
  const auto row = split(csv[1], ',');
  EXPECT_EQ(std::strtod(row[8].c_str(), nullptr), 1.0 / 3.0) << row[8];
  EXPECT_EQ(std::strtod(row[9].c_str(), nullptr), 0.1 + 0.2) << row[9];
  EXPECT_EQ(row[9], "0.30000000000000004");
}

TEST(Report, EveryFormatNamesTheUnitUnderTestAndTheOperator) {
  ReportInfo info;
  info.campaign_name = "lab";
  info.unit_under_test = {"FOG \"3000\", rev B", "SN-0042"};
  info.operator_name = "A. <Lab>";
  const Report r = computeReport(sample(), kLimits, info);
  const auto csv = lines(formatCsv(r));
  for (std::size_t i = 1; i < csv.size(); ++i) {
    // RFC 4180: the model's comma and quotes are quoted, so the row still ends in the three fields.
    const std::string tail = ",\"FOG \"\"3000\"\", rev B\",SN-0042,A. <Lab>,";  // no stored campaign: no verdict
    ASSERT_GE(csv[i].size(), tail.size());
    EXPECT_EQ(csv[i].substr(csv[i].size() - tail.size()), tail) << csv[i];
  }
  EXPECT_NE(formatMarkdown(r).find("Unit under test: FOG \"3000\", rev B, serial SN-0042. Operator: A. &lt;Lab&gt;."),
            std::string::npos);
  EXPECT_NE(
      formatHtml(r).find("Unit under test: FOG &quot;3000&quot;, rev B, serial SN-0042. Operator: A. &lt;Lab&gt;."),
      std::string::npos)
      << formatHtml(r).substr(0, 800);
  // Nothing given: no line, and empty CSV fields rather than placeholders.
  const Report bare = computeReport(sample(), kLimits);
  EXPECT_EQ(formatMarkdown(bare).find("Unit under test"), std::string::npos);
  EXPECT_EQ(lines(formatCsv(bare))[1].substr(lines(formatCsv(bare))[1].size() - 3), ",,,");
}

// Counts the cell separators of a Markdown table row (escaped pipes are part of a cell).
int pipes(const std::string& line) {
  int n = 0;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '|' && (i == 0 || line[i - 1] != '\\')) ++n;
  }
  return n;
}

TEST(Report, MarkdownHasTheRmsMatrixStatisticsAndTrialTables) {
  std::vector<TrialOutcome> o = sample();
  o[1].trial_id = "a|<b>";
  ReportInfo info;
  info.campaign_name = "lab";
  info.reference = ReferenceSource::kSurveyed;
  info.surveyed_heading_deg = 123.45;
  const std::string md = formatMarkdown(computeReport(o, kLimits, info));
  const auto ls = lines(md);
  EXPECT_EQ(ls[0], "# Campaign report: lab");
  EXPECT_NE(md.find("Reference heading: surveyed (123.4500 deg)."), std::string::npos);

  // Fig. 7 shape: rows algorithm, columns azimuth then "all".
  const auto rms_at = std::find(ls.begin(), ls.end(), "## RMS heading error [deg]");
  ASSERT_NE(rms_at, ls.end());
  EXPECT_EQ(*(rms_at + 2), "| algorithm | 0° | 60° | all |");
  EXPECT_EQ(*(rms_at + 3), "|---|---:|---:|---:|");
  EXPECT_EQ(*(rms_at + 4), "| fixed | 0.2236 | 0.2739 | 0.2582 |");
  EXPECT_EQ(*(rms_at + 5), "| continuous | 0.0500 | — | 0.0500 |");
  EXPECT_EQ(*(rms_at + 6), "| continuous-ext | — | — | — |");

  // Every table row has as many cells as its header.
  int header_pipes = -1;
  int tables = 0;
  for (const std::string& l : ls) {
    if (l.empty() || l[0] != '|') {
      header_pipes = -1;
      continue;
    }
    if (header_pipes < 0) {
      header_pipes = pipes(l);
      ++tables;
    }
    EXPECT_EQ(pipes(l), header_pipes) << l;
  }
  EXPECT_EQ(tables, 4);
  EXPECT_NE(md.find("| a\\|&lt;b&gt; |"), std::string::npos);  // pipe and markup in the id are escaped
  // Per-trial table: one line per outcome.
  const auto trials_at = std::find(ls.begin(), ls.end(), "## Trials");
  ASSERT_NE(trials_at, ls.end());
  EXPECT_EQ(ls.end() - (trials_at + 4), static_cast<std::ptrdiff_t>(o.size()));
}

TEST(Report, ReferenceNoteSaysTheSource) {
  ReportInfo info;
  info.reference = ReferenceSource::kTruth;
  EXPECT_NE(formatMarkdown(computeReport(sample(), kLimits, info)).find("Reference heading: truth"), std::string::npos);
  info.reference = ReferenceSource::kMeanOfTrials;
  EXPECT_NE(formatMarkdown(computeReport(sample(), kLimits, info))
                .find("Reference heading: the mean of the campaign's trials"),
            std::string::npos);
}

// Tags must nest: a stack of open elements, void elements and <x/> excepted.
void expectWellNested(const std::string& html) {
  static const std::regex tag(R"(<(/?)([a-zA-Z][a-zA-Z0-9]*)([^>]*)>)");
  std::vector<std::string> stack;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), tag); it != std::sregex_iterator(); ++it) {
    const std::string name = (*it)[2];
    const std::string rest = (*it)[3];
    if (name == "meta" || name == "br") continue;
    if (!rest.empty() && rest.back() == '/') continue;
    if ((*it)[1] == "/") {
      ASSERT_FALSE(stack.empty()) << "closing " << name << " with nothing open";
      ASSERT_EQ(stack.back(), name) << "misnested at offset " << it->position();
      stack.pop_back();
    } else {
      stack.push_back(name);
    }
  }
  EXPECT_TRUE(stack.empty()) << stack.size() << " unclosed, first " << (stack.empty() ? "" : stack.front());
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

TEST(Report, HtmlIsSelfContainedEscapedAndWellNested) {
  const Report r = sampleReport();
  const std::string html = formatHtml(r);
  EXPECT_EQ(html.rfind("<!DOCTYPE html>\n<html", 0), 0u);
  EXPECT_EQ(html.substr(html.size() - 8), "</html>\n");
  expectWellNested(html);
  EXPECT_NE(html.find("<title>Campaign report: bench &lt;A&gt; &amp; &quot;B&quot;</title>"), std::string::npos);
  EXPECT_EQ(html.find("<A>"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);  // nothing fetched from elsewhere
  EXPECT_EQ(html.find("href=\"http"), std::string::npos);
  // The scatter: one panel per algorithm (3), one point per completed trial (7).
  EXPECT_EQ(count(html, "<svg"), 3u);
  EXPECT_EQ(count(html, "<circle"), 7u);
  EXPECT_EQ(html.find("Allan"), std::string::npos);  // no curves, no section
  EXPECT_EQ(count(html, "<table>"), 4u);
}

TEST(Report, HtmlScatterPlacesErrorsOnASymmetricAxis) {
  // Errors +0.4 and −0.4 (RMS 0.4) with a nice limit of 0.5: the points sit 0.4/0.5 of the
  // half-height from the middle line, mirrored, on the dashed ±RMS lines.
  std::vector<TrialOutcome> o = {completed(0, Algorithm::kFixed, 0.0, 0, 0.4),
                                 completed(1, Algorithm::kFixed, 180.0, 0, -0.4)};
  const std::string html = formatHtml(computeReport(o, {}));
  static const std::regex point(R"re(<circle cx="([0-9.]+)" cy="([0-9.]+)" r="3")re");
  std::vector<std::pair<double, double>> xy;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), point); it != std::sregex_iterator(); ++it) {
    xy.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  }
  ASSERT_EQ(xy.size(), 2u);
  const double mid = 0.5 * (xy[0].second + xy[1].second);
  const double plot_h = 220.0 - 24.0 - 40.0;
  EXPECT_NEAR(mid - xy[0].second, 0.4 / 0.5 * plot_h / 2.0, 0.01);
  EXPECT_LT(xy[0].first, xy[1].first);  // 0° left of 180°
  EXPECT_NE(html.find(">0.5</text>"), std::string::npos);
  EXPECT_NE(html.find(">-0.5</text>"), std::string::npos);
}

TEST(Report, HtmlAllanSectionDrawsEachDataset) {
  std::vector<AllanCurveRow> allan;
  for (double tau : {1.0, 10.0, 100.0}) {
    allan.push_back({"before", tau, 0.1 / std::sqrt(tau), 0.09 / std::sqrt(tau), 0.11 / std::sqrt(tau)});
    allan.push_back({"after <comp>", tau, 0.01 / std::sqrt(tau), 0.009 / std::sqrt(tau), 0.011 / std::sqrt(tau)});
  }
  const std::string html = formatHtml(sampleReport(), allan);
  expectWellNested(html);
  EXPECT_NE(html.find("Allan deviation of the equivalent east gyro"), std::string::npos);
  EXPECT_EQ(count(html, "<svg"), 3u + 1u);       // three scatter panels, one Allan plot
  EXPECT_EQ(count(html, "<polyline"), 2u * 3u);  // curve + lo + hi per dataset
  EXPECT_NE(html.find("after &lt;comp&gt;"), std::string::npos);
  EXPECT_EQ(count(html, "<table>"), 5u);
}

TEST(Report, EmptyInputGivesHeaderOnly) {
  const Report r = computeReport({}, {});
  EXPECT_TRUE(r.rows.empty());
  EXPECT_EQ(lines(formatCsv(r)).size(), 1u);
  expectWellNested(formatHtml(r));
}

TEST(Report, StatusNamesRoundTrip) {
  for (OutcomeStatus s :
       {OutcomeStatus::kCompleted, OutcomeStatus::kFailed, OutcomeStatus::kAborted, OutcomeStatus::kPending}) {
    EXPECT_EQ(outcomeStatusFromName(outcomeStatusName(s)), s);
  }
  EXPECT_FALSE(outcomeStatusFromName("done").has_value());
}

TEST(Report, InfoFromPlan) {
  CampaignPlan plan = campaignPlanFromJson(nlohmann::json{{"name", "p"},
                                                          {"azimuths_deg", {0}},
                                                          {"bench", {{"reference", "mean-of-trials"}}},
                                                          {"devices",
                                                           {{"turntable", {{"kind", "modbus"}, {"url", "tcp://h:502"}}},
                                                            {"imu", {{"kind", "socketcan"}, {"interface", "can0"}}}}},
                                                          {"converge_threshold_deg", 0.3}});
  const ReportInfo info = reportInfoFromPlan(plan);
  EXPECT_EQ(info.campaign_name, "p");
  EXPECT_EQ(info.reference, ReferenceSource::kMeanOfTrials);
  EXPECT_EQ(info.converge_threshold_deg, 0.3);
}

}  // namespace
}  // namespace nf::bench
