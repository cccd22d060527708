#include "nf/bench/resumable_campaigns.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>

#include "nf/input/json_input.h"

namespace nf::bench {

namespace {
// The fields that name who and what is tested: a resume may be offered for another unit (the
// operator then chooses it explicitly), so they are left out of the comparison and reported. The
// simulated world's speed is left out too: a faster run is still the same campaign (as with
// `nfbench run --speed`).
nlohmann::json withoutUnit(nlohmann::json plan) {
  plan.erase("unit_under_test");
  plan.erase("operator");
  // Several units: each unit's serial and model (its connection, mounting and seed stay: they are
  // the campaign's).
  if (plan.contains("units") && plan["units"].is_array()) {
    for (nlohmann::json& u : plan["units"]) {
      u.erase("serial");
      u.erase("model");
    }
  }
  if (plan.contains("devices") && plan["devices"].contains("simulation")) plan["devices"]["simulation"].erase("speed");
  return plan;
}
}  // namespace

std::vector<ResumableCampaign> resumableCampaigns(const db::Store& store, const CampaignPlan& plan) {
  const nlohmann::json wanted_full = campaignPlanToJson(plan);
  const nlohmann::json wanted = withoutUnit(wanted_full);
  std::vector<ResumableCampaign> found;
  for (const db::CampaignRecord& c : store.campaigns()) {
    if (c.status == db::CampaignStatus::kCompleted) continue;
    ResumableCampaign r;
    try {
      // Through the plan reader: a stored plan is compared in its canonical form, and one the
      // reader refuses (a damaged or foreign row) is not offered.
      r.plan = campaignPlanFromJson(input::parseJson(c.plan_json, "campaign " + std::to_string(c.id) + " plan"),
                                    "campaign " + std::to_string(c.id) + " plan");
    } catch (const std::exception&) {
      continue;
    }
    const nlohmann::json stored_full = campaignPlanToJson(r.plan);
    if (withoutUnit(stored_full) != wanted) continue;
    r.same_unit = stored_full == wanted_full;
    r.id = c.id;
    r.name = c.name;
    r.status = c.status;
    r.planned = static_cast<int>(store.trials(c.id).size());
    r.finished = static_cast<int>(store.finishedTrials(c.id).size());
    r.uut_model = r.plan.unit_under_test.model;
    r.uut_serial = r.plan.unit_under_test.serial;
    if (hasUnits(r.plan)) {
      // Several units: their serials, in plan order.
      r.uut_serial.clear();
      for (const UnitConfig& u : r.plan.units) r.uut_serial += (r.uut_serial.empty() ? "" : ", ") + u.serial;
    }
    r.operator_name = r.plan.operator_name;
    r.created_utc = c.created_utc;
    found.push_back(std::move(r));
  }
  std::reverse(found.begin(), found.end());  // campaigns() is oldest first
  return found;
}

std::string describeResumable(const ResumableCampaign& c) {
  const std::string unit = c.uut_serial.empty() ? std::string("no serial") : "serial " + c.uut_serial;
  return fmt::format("campaign {} ({}, {} of {} trials finished, {})", c.id, unit, c.finished, c.planned,
                     db::toString(c.status));
}

}  // namespace nf::bench
