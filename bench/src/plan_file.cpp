// A campaign plan read from its file once (plan_file.h), and loadCampaignPlan on it.
#include "nf/bench/plan_file.h"

#include <filesystem>

#include "nf/input/json_input.h"
#include "plan_reader.h"

namespace nf::bench {

std::string planDirOf(const std::string& plan_path) {
  const std::string dir = std::filesystem::path(plan_path).parent_path().string();
  return dir.empty() ? "." : dir;
}

PlanFile readPlanFile(const std::string& path) {
  nlohmann::json doc;
  try {
    doc = input::readJsonFile(path, "campaign plan");
  } catch (const input::InputError& e) {
    throw ConfigError(e.what());
  }
  return {campaignPlanFromJson(doc, path), planDirOf(path), path};
}

est::Parameters planFileParameters(const PlanFile& file) {
  if (file.path.empty() || file.plan.devices.simulation.parameters_file.empty()) {
    return planParameters(file.plan, file.dir);
  }
  try {
    return planParameters(file.plan, file.dir);
  } catch (const ConfigError& e) {
    throw ConfigError(file.path + ": campaign.devices.simulation.parameters_file: " + e.what(),
                      "campaign.devices.simulation.parameters_file");
  }
}

CampaignPlan loadCampaignPlan(const std::string& path) {
  PlanFile file = readPlanFile(path);
  // Loaded now, so that a bad parameter file is refused with the plan rather than at the first trial.
  if (!file.plan.devices.simulation.parameters_file.empty()) planFileParameters(file);
  return std::move(file.plan);
}

void setUnitUnderTest(CampaignPlan& plan, const std::optional<std::string>& model,
                      const std::optional<std::string>& serial, const std::optional<std::string>& operator_name,
                      const std::string& source) {
  // In the order the plan's reader reads them, so the first bad one is the one it would name.
  const plan_detail::Context ctx(source);
  const auto checked = [&ctx](const char* path, const std::string& value) {
    std::string text = ctx.printable(path, value);
    plan_detail::checkLabelLength(ctx, path, text);
    return text;
  };
  if (hasUnits(plan) && (model || serial)) {
    ctx.fail("campaign.unit_under_test", "this plan has units: each unit's serial and model are in units[]");
  }
  CampaignPlan changed = plan;
  if (model) changed.unit_under_test.model = checked("campaign.unit_under_test.model", *model);
  if (serial) changed.unit_under_test.serial = checked("campaign.unit_under_test.serial", *serial);
  if (operator_name) changed.operator_name = checked("campaign.operator", *operator_name);
  plan = std::move(changed);
}

}  // namespace nf::bench
