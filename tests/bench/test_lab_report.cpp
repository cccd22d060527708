// The lab report over any ResultSource (here a bench's SQLite file, so no server is needed):
// selection by bench, unit and start date in time order, the --since format, and the unit history
// computed from the trials' own heading errors.
#include "nf/bench/lab_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/database/store.h"

namespace nf::bench {
namespace {

std::string demoPlan() {
  std::ifstream in(std::string(NF_EXAMPLES_DIR) + "/demo-campaign.json");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A campaign of the demo plan whose continuous-ext trials at azimuth 0 have the given errors.
db::RowId addCampaign(db::Store& s, const std::string& bench, const std::string& serial, const std::string& started,
                      const std::vector<double>& errors_deg) {
  db::NewCampaign c;
  c.name = "c";
  c.plan_json = demoPlan();
  c.parameters_json = "{}";
  c.provenance.nfbench_version = "test";
  c.provenance.host = "pc";
  c.provenance.started_utc = started;
  c.provenance.uut_serial = serial;
  c.provenance.uut_model = "IMU-9";
  c.provenance.bench_id = bench;
  const db::RowId id = s.createCampaign(c);
  std::vector<db::PlannedTrial> plan;
  for (std::size_t i = 0; i < errors_deg.size(); ++i) plan.push_back({static_cast<int>(i), 0.0, "continuous-ext", 0});
  const std::vector<db::RowId> ids = s.insertPlannedTrials(id, plan);
  for (std::size_t i = 0; i < ids.size(); ++i) {
    db::TrialResultRecord r;
    r.trial_id = ids[i];
    r.result.final_heading_deg = errors_deg[i];
    r.result.heading_error_deg = errors_deg[i];
    r.result.heading_sigma_deg = 0.05;
    r.result.predicted_sigma_deg = 0.09;
    r.result.duration_s = 60;
    s.markRunning(ids[i], 1);
    s.finishTrial(r);
  }
  return id;
}

TEST(LabReport, SelectsByBenchUnitAndDateInTimeOrder) {
  db::Store s = db::Store::open(":memory:");
  addCampaign(s, "bench-b", "SN1", "2026-05-01T08:00:00.000Z", {0.1});
  addCampaign(s, "bench-a", "SN1", "2026-03-01T08:00:00.000Z", {0.2});
  addCampaign(s, "bench-a", "SN2", "2026-04-01T08:00:00.000Z", {0.3});
  auto starts = [&](const CampaignSelection& sel) {
    std::string out;
    for (const db::CampaignRecord& c : selectCampaigns(s, sel)) out += c.provenance.started_utc.substr(0, 10) + " ";
    return out;
  };
  EXPECT_EQ(starts({}), "2026-03-01 2026-04-01 2026-05-01 ");
  EXPECT_EQ(starts({"bench-a", "", ""}), "2026-03-01 2026-04-01 ");
  EXPECT_EQ(starts({"", "SN1", ""}), "2026-03-01 2026-05-01 ");
  EXPECT_EQ(starts({"", "", "2026-04-01"}), "2026-04-01 2026-05-01 ");
  EXPECT_EQ(starts({"", "", "2026-04-01T08:00:01"}), "2026-05-01 ");
  EXPECT_EQ(starts({"bench-b", "SN2", ""}), "");
}

TEST(LabReport, SinceMustBeADateOrAUtcTime) {
  for (const char* ok :
       {"2026-03-01", "2026-03-01T10:00", "2026-03-01T10:00:05", "2026-03-01T10:00:05.5Z", "2026-03-01T10:00Z"}) {
    EXPECT_NO_THROW(checkSince(ok, "--since")) << ok;
  }
  for (const char* bad : {"March", "2026-3-01", "2026/03/01", "2026-03-01 10:00", "2026-03-01T10", "20260301"}) {
    try {
      checkSince(bad, "--since");
      ADD_FAILURE() << bad << " accepted";
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string("--since '") + bad + "' is not a date YYYY-MM-DD or a UTC time YYYY-MM-DDTHH:MM[:SS]");
    }
  }
}

TEST(LabReport, HistoryGivesEachCampaignsRmsWithItsChiSquareInterval) {
  db::Store s = db::Store::open(":memory:");
  const std::vector<double> march = {0.1, -0.2, 0.15, 0.05};
  const std::vector<double> may = {0.4, -0.3, 0.5, -0.45, 0.35};
  addCampaign(s, "bench-a", "SN1", "2026-05-01T08:00:00.000Z", may);
  addCampaign(s, "bench-b", "SN1", "2026-03-01T08:00:00.000Z", march);
  addCampaign(s, "bench-a", "SN2", "2026-04-01T08:00:00.000Z", {1.0});
  const std::vector<CampaignReport> reports = loadLabReport(s, {"", "SN1", ""});
  ASSERT_EQ(reports.size(), 2u);
  const std::string csv = formatHistoryCsv(reports);
  std::istringstream lines(csv);
  std::string header, first, second, extra;
  std::getline(lines, header);
  std::getline(lines, first);
  std::getline(lines, second);
  EXPECT_FALSE(std::getline(lines, extra)) << "one algorithm per campaign: " << csv;
  EXPECT_EQ(header,
            "uut_serial,uut_model,bench_id,campaign,started_utc,algorithm,n,rms_deg,rms_lo_deg,rms_hi_deg,"
            "predicted_sigma_deg");
  // March first (time order), with the RMS of its own four errors.
  const double rms_march = std::sqrt((0.01 + 0.04 + 0.0225 + 0.0025) / 4);
  std::istringstream f(first);
  std::vector<std::string> cols;
  for (std::string col; std::getline(f, col, ',');) cols.push_back(col);
  ASSERT_EQ(cols.size(), 11u) << first;
  EXPECT_EQ(cols[0], "SN1");
  EXPECT_EQ(cols[2], "bench-b");
  EXPECT_EQ(cols[3], reports[0].campaign.uuid);
  EXPECT_EQ(cols[5], "continuous-ext");
  EXPECT_EQ(cols[6], "4");
  EXPECT_NEAR(std::stod(cols[7]), rms_march, 1e-15);
  // The 95 % χ² interval of an RMS of n = 4: RMS·sqrt(n/χ²(0.975, 4)), RMS·sqrt(n/χ²(0.025, 4)).
  EXPECT_NEAR(std::stod(cols[8]), rms_march * std::sqrt(4 / 11.143287), 1e-5);
  EXPECT_NEAR(std::stod(cols[9]), rms_march * std::sqrt(4 / 0.484419), 1e-5);
  EXPECT_NE(second.find(",bench-a," + reports[1].campaign.uuid + ",2026-05-01T08:00:00.000Z,continuous-ext,5,"),
            std::string::npos)
      << second;
  // The per-trial tables name trials by their global id.
  EXPECT_EQ(reports[0].stored.report.trials.at(0).trial_id, s.trials(reports[0].campaign.id).at(0).uuid);
}

}  // namespace
// RFC 4180 records: a quoted field may hold a line break, which is not the end of a record.
std::vector<std::vector<std::string>> csvRecords(const std::string& text) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.push_back(field);
      field.clear();
    } else if (c == '\n') {
      fields.push_back(field);
      field.clear();
      records.push_back(fields);
      fields.clear();
    } else {
      field += c;
    }
  }
  return records;
}

TEST(LabReport, CsvKeepsAQuotedLineBreakInsideItsRow) {
  db::Store s = db::Store::open(":memory:");
  addCampaign(s, "bench-a", "SN1", "2026-03-01T08:00:00.000Z", {0.1, -0.2});
  addCampaign(s, "bench-b", "SN1", "2026-04-01T08:00:00.000Z", {0.3});
  std::vector<CampaignReport> reports = loadLabReport(s, {});
  ASSERT_EQ(reports.size(), 2u);
  reports[0].stored.report.info.operator_name = "night\nshift";
  const std::vector<std::vector<std::string>> records = csvRecords(formatLabCsv(reports));
  const std::size_t rows = reports[0].stored.report.rows.size() + reports[1].stored.report.rows.size();
  ASSERT_EQ(records.size(), 1 + rows);
  const std::vector<std::string>& header = records[0];
  ASSERT_EQ(header.size(), 26u);
  EXPECT_EQ(header[0], "bench_id");
  EXPECT_EQ(header[header.size() - 2], "operator");
  EXPECT_EQ(header.back(), "campaign_verdict");
  for (std::size_t i = 1; i < records.size(); ++i) {
    const std::vector<std::string>& r = records[i];
    ASSERT_EQ(r.size(), header.size()) << i;
    const bool first = i <= reports[0].stored.report.rows.size();
    EXPECT_EQ(r[0], first ? "bench-a" : "bench-b") << i;
    EXPECT_EQ(r[1], reports[first ? 0 : 1].campaign.uuid) << i;
    EXPECT_EQ(r[r.size() - 2], first ? "night\nshift" : "") << i;
    const Report& report = reports[first ? 0 : 1].stored.report;
    ASSERT_TRUE(report.info.completed.has_value());
    EXPECT_EQ(r.back(), campaignVerdict(report, *report.info.completed).word) << i;
  }
}

}  // namespace nf::bench
