#pragma once
// A campaign plan as read from its file, once: the plan with the directory that resolves its
// relative names, its parameters, and the unit under test given outside the file. What a campaign
// session runs (campaign_session.h); loadCampaignPlan (campaign_plan.h) is written on it.
#include <optional>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/estimation/parameters.h"

namespace nf::bench {

/// A plan with the directory that resolves its relative file names (parameters_file, profiles, a
/// replayed log): what a campaign session runs (campaign_session.h).
struct PlanFile {
  CampaignPlan plan;
  std::string dir = ".";
  std::string path;  ///< the file it was read from, for errors; "" for a plan not read from a file
};
/// The directory of a plan file that resolves its relative names: "." when the path names none.
std::string planDirOf(const std::string& plan_path);
/// Read, parse and validate a file, once; its parameters_file is not read here (planFileParameters).
PlanFile readPlanFile(const std::string& path);
/// planParameters(file.plan, file.dir). A parameters_file of a plan read from a file that cannot be
/// loaded is refused naming the plan file and the field, as loadCampaignPlan refuses it.
est::Parameters planFileParameters(const PlanFile& file);
/// Who and what is tested, given outside the plan (nfbench run --uut-model, --uut-serial,
/// --operator): set where given, checked as the plan's reader checks those fields, `source`
/// prefixing the error; the plan is unchanged when one is refused.
void setUnitUnderTest(CampaignPlan& plan, const std::optional<std::string>& model,
                      const std::optional<std::string>& serial, const std::optional<std::string>& operator_name,
                      const std::string& source);

/// The serial (and model) of every unit of a multi-unit plan, given outside it (the desktop app's
/// unit dialog, which asks each in turn): `units[i]` replaces units[i]'s serial and model, checked
/// as the reader checks them (printable, at most 200 characters, serials unique and not empty),
/// naming `campaign.units[i].serial`. `units` must hold one entry per unit of the plan. The plan
/// is unchanged when one is refused.
void setUnitSerials(CampaignPlan& plan, const std::vector<UnitUnderTest>& units, const std::string& source);

}  // namespace nf::bench
