#pragma once
// What the plan tests share (test_campaign_plan.cpp, test_plan_refusals.cpp, test_plan_trials.cpp):
// the smallest plan document, and the message a plan document is refused with, its field checked
// against the message on the way.
#include <gtest/gtest.h>

#include <string>

#include "config_error_check.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/parameter_file.h"

namespace nf::bench::testing {

/// A plan of two azimuths and nothing else: every other field its default.
inline nlohmann::json minimal() {
  return nlohmann::json{{"name", "t"}, {"azimuths_deg", {0.0, 90.0}}};
}

/// The message `doc` is refused with, or "(accepted)".
inline std::string errorOf(const nlohmann::json& doc, const std::string& source = "") {
  try {
    campaignPlanFromJson(doc, source);
  } catch (const ConfigError& e) {
    // Every refusal carries its field beside the message (an editor marks it from there): the
    // path the message names first, or a field inside it (an embedded parameter document's).
    EXPECT_FALSE(e.field().empty()) << e.what();
    EXPECT_EQ(fieldDisagreement(e, source), "");
    return e.what();
  }
  return "(accepted)";
}

}  // namespace nf::bench::testing
