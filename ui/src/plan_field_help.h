#pragma once
// The help texts of the campaign editor's fields (plan_field_help.cpp), for the editor's tooltips.
#include <vector>

namespace nf::ui {

struct PlanFieldHelp {
  const char* path;  ///< the JSON path a refusal names ("campaign.limits.pass_deg" for every algorithm)
  const char* text;
};

const std::vector<PlanFieldHelp>& planFieldHelpTable();

}  // namespace nf::ui
