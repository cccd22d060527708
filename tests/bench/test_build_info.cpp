// nf::bench::findCampaignPlan's lookup order (docs/install.md "Examples by name") and docRef, against
// files this test makes itself and the examples directory the build names.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "nf/bench/build_info.h"

namespace fs = std::filesystem;

namespace {

// Runs the test body from a fresh empty directory, as a user with no checkout around would.
class FindCampaignPlan : public ::testing::Test {
 protected:
  void SetUp() override {
    old_ = fs::current_path();
    dir_ = fs::temp_directory_path() /
           ("nf_find_plan_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    fs::current_path(dir_);
  }
  void TearDown() override {
    fs::current_path(old_);
    fs::remove_all(dir_);
  }
  fs::path old_;
  fs::path dir_;
};

TEST_F(FindCampaignPlan, AnExampleIsFoundByItsBareName) {
  const fs::path demo = fs::path(nf::bench::examplesDir()) / "demo-campaign.json";
  if (!fs::is_regular_file(demo)) GTEST_SKIP() << demo << " is not installed (a package build)";
  EXPECT_EQ(fs::path(nf::bench::findCampaignPlan("demo")), demo);
  EXPECT_EQ(fs::path(nf::bench::findCampaignPlan("demo-campaign")),
            fs::path(nf::bench::examplesDir()) / "demo-campaign.json");
  EXPECT_EQ(fs::path(nf::bench::findCampaignPlan("demo-campaign.json")), demo);
}

TEST_F(FindCampaignPlan, AFileOfThatNameHereComesFirst) {
  std::ofstream("demo") << "{}";
  EXPECT_EQ(nf::bench::findCampaignPlan("demo"), "demo");
}

TEST_F(FindCampaignPlan, APathWithADirectoryIsNeverLookedUpAmongTheExamples) {
  // Even where the examples have a demo-campaign.json: plans/demo is the user's own (missing) file.
  EXPECT_EQ(nf::bench::findCampaignPlan("plans/demo"), "plans/demo");
  EXPECT_EQ(nf::bench::findCampaignPlan("./demo"), "./demo");
}

TEST_F(FindCampaignPlan, AnUnknownNameIsOneLineNamingTheOptionAndTheDirectory) {
  try {
    nf::bench::findCampaignPlan("nosuch", "--campaign");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what, "--campaign nosuch: no such file here, nor nosuch, nosuch-campaign.json or nosuch.json in " +
                        std::string(nf::bench::examplesDir()));
  }
}

TEST(BuildInfo, DocRefJoinsTheDocumentationRootAndTheCitedPath) {
  EXPECT_EQ(nf::bench::docRef("docs/campaign-plan.md"), std::string(nf::bench::docRoot()) + "/docs/campaign-plan.md");
  // In a developer build the root is the checkout, in the package /usr/share/doc/nfbench: the
  // page exists in both (the package test checks the installed one).
  const fs::path page = nf::bench::docRef("docs/campaign-plan.md");
  if (fs::exists(nf::bench::docRoot())) {
    EXPECT_TRUE(fs::is_regular_file(page)) << page;
  }
}

TEST(BuildInfo, TheVersionIsTheProjectVersionFirst) {
  const std::string version(nf::bench::version());
  const std::string project(nf::bench::projectVersion());
  EXPECT_EQ(version.substr(0, project.size()), project);
  EXPECT_TRUE(version.size() == project.size() || version.compare(project.size(), 5, "+git.") == 0) << version;
}

}  // namespace
