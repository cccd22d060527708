// Several units on one table through the command line into SQLite and a real PostgreSQL lab store
// (docs/bench.md "Several units", docs/lab-store.md "Schema"): a 4-unit simulated campaign
// publishing as it runs lands every unit's every trial once, with its units; `publish` afterwards
// has nothing left; every report format holds each unit; a unit's history is the same from the
// bench's file and from the lab store, and holds that unit alone.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <pqxx/pqxx>
#include <string>

#include "../store_test_util.h"
#include "lab_test_util.h"
#include "nf/database/store.h"
#include "pg_server.h"

namespace nf::db {
namespace {

using testing::nfbench;
using testing::Outcome;
using testing::PgSuite;
using testing::readText;
using testing::ScratchDir;

class LabUnits : public PgSuite<LabUnits> {
 protected:
  LabUnits() : PgSuite("u") {}
  std::string uri() const { return server_->uri(db_); }
  long long count(const std::string& sql) const {
    pqxx::connection c(uri());
    pqxx::work w(c);
    return w.exec1(sql)[0].as<long long>();
  }
  // examples/units-campaign.json (four units on one bus) made short: 2 azimuths × 2 algorithms.
  std::string plan(const std::string& to) const {
    nlohmann::json doc = nlohmann::json::parse(readText(std::string(NF_SOURCE_DIR) + "/examples/units-campaign.json"));
    doc["azimuths_deg"] = {0.0, 90.0};
    doc["repeats"] = 1;
    doc["algorithms"] = {"fixed", "continuous"};
    doc["durations"] = {{"settle_s", 1.0}, {"coarse_s", 18.0}, {"fine_s", 20.0}};
    doc["two_position"] = {{"flip_time_s", 10.0}, {"flip_duration_s", 5.0}};
    doc["rotation_rate_deg_s"] = 20.0;
    doc["publish_to"] = to;
    const std::string path = dir_.file("units.json");
    std::ofstream(path) << doc.dump(2);
    return path;
  }
  ScratchDir dir_;
};

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST_F(LabUnits, AFourUnitCampaignLandsEveryUnitInTheFileAndTheLabStoreWithItsOwnReportsAndHistory) {
  const std::string db = dir_.file("bench.db");
  const Outcome run =
      nfbench(dir_, {"run", "--campaign", plan(uri()), "--db", db, "--sim", "--quiet", "--bench-id", "bench-u"});
  ASSERT_EQ(run.code, 0) << run.err;
  // 4 plan trials × 4 units, each its own row.
  EXPECT_NE(run.out.find("16 of 16 trials finished"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("Units compared"), std::string::npos) << run.out;
  for (const char* serial : {"FOG-1001", "FOG-1002", "FOG-1003", "FOG-1004"}) {
    EXPECT_NE(run.out.find(std::string("(") + serial + "): RMS heading error"), std::string::npos) << run.out;
  }
  EXPECT_NE(run.out.find("trials 16 new, 16 of 16 finished there"), std::string::npos) << run.out;

  OpenMode ro;
  ro.create_if_missing = false;
  ro.read_only = true;
  const Store local = Store::open(db, ro);
  const CampaignRecord campaign = local.campaigns().at(0);
  ASSERT_EQ(campaign.units.size(), 4u);
  EXPECT_EQ(count("SELECT count(*) FROM campaign_units"), 4);
  EXPECT_EQ(count("SELECT count(*) FROM campaign_units WHERE serial = 'FOG-1003' AND unit = 2"), 1);
  EXPECT_EQ(count("SELECT count(*) FROM trials"), 16);
  for (int u = 0; u < 4; ++u) {
    EXPECT_EQ(count("SELECT count(*) FROM trials WHERE unit = " + std::to_string(u)), 4) << u;
  }
  // Every trial with its own unit in both stores.
  for (const FinishedTrial& t : local.finishedTrials(campaign.id)) {
    EXPECT_EQ(
        count("SELECT count(*) FROM trials WHERE uuid = '" + t.row.uuid + "' AND unit = " + std::to_string(t.row.unit)),
        1);
  }
  EXPECT_GT(count("SELECT count(*) FROM events WHERE unit = 3"), 0);

  // publish afterwards finds every unit's trial there already.
  const Outcome again = nfbench(dir_, {"publish", "--db", db, "--to", uri(), "--quiet"});
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_NE(again.out.find("trials 0 new, 16 already there"), std::string::npos) << again.out;

  // Every format holds every unit.
  const Outcome md = nfbench(dir_, {"report", "--db", db, "--format", "md"});
  ASSERT_EQ(md.code, 0) << md.err;
  EXPECT_NE(md.out.find("## Units compared"), std::string::npos) << md.out;
  EXPECT_EQ(occurrences(md.out, "\n## Unit "), 4u) << md.out;
  const Outcome html = nfbench(dir_, {"report", "--db", db, "--format", "html"});
  ASSERT_EQ(html.code, 0) << html.err;
  EXPECT_EQ(occurrences(html.out, "<section class=\"unit\">"), 4u);
  EXPECT_EQ(occurrences(html.out, "<html"), 1u);
  const Outcome csv = nfbench(dir_, {"report", "--db", db, "--format", "csv"});
  ASSERT_EQ(csv.code, 0) << csv.err;
  // Two algorithms × (two azimuths + all) rows per unit, and the header.
  EXPECT_EQ(testing::lines(csv.out), 1u + 4u * 6u) << csv.out;
  EXPECT_EQ(occurrences(csv.out, ",FOG-1002,"), 6u) << csv.out;

  // One unit's history: from the bench's file and from the lab store, the same, and that unit's.
  for (const char* format : {"csv", "md"}) {
    const Outcome mine = nfbench(dir_, {"report", "--db", db, "--unit", "FOG-1003", "--history", "--format", format});
    const Outcome lab = nfbench(dir_, {"report", "--db", uri(), "--unit", "FOG-1003", "--history", "--format", format});
    ASSERT_EQ(mine.code, 0) << mine.err;
    ASSERT_EQ(lab.code, 0) << lab.err;
    EXPECT_EQ(lab.out, mine.out) << format;
    EXPECT_NE(mine.out.find("FOG-1003"), std::string::npos) << mine.out;
    EXPECT_EQ(mine.out.find("FOG-1002"), std::string::npos) << mine.out;
  }
  // A unit's history holds its own numbers: its row of the single-campaign report.
  const Outcome unit_csv = nfbench(dir_, {"report", "--db", db, "--unit", "FOG-1003", "--history", "--format", "csv"});
  EXPECT_EQ(testing::lines(unit_csv.out), 1u + 2u) << unit_csv.out;  // header + one row per algorithm
}

}  // namespace
}  // namespace nf::db
