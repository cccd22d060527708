#pragma once
// The campaign plan's fields as data (docs/campaign-plan.md "Fields"): path, kind, allowed range,
// default, and for the fields an operator edits a label, a unit and the help text. The same table
// reads, writes and compares plans (campaign_plan.h), so an editor built from this list shows
// exactly the fields the reader accepts, with its ranges and defaults, and cannot drift from it.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace nf::bench {

/// An interval of allowed values; open ends are excluded. Integers use it too ([1, 1000]).
struct PlanRange {
  double lo;
  double hi;
  bool lo_open = false;
  bool hi_open = false;
  bool contains(double v) const;
  /// "[0, 360)", as every refusal of the plan writes it.
  std::string text() const;
};

enum class PlanFieldKind {
  kNumber,      ///< a number in `range`
  kInteger,     ///< an integer in `range`
  kSeed,        ///< an integer in [0, 2^64 − 1]
  kText,        ///< a string
  kChoice,      ///< one of `choices`
  kChoiceList,  ///< distinct values of `choices`, in order
  kNumberList,  ///< a list of numbers, each in `range`
  kOther,       ///< an object or a value with its own rules (parameters, limits, vectors)
};

/// Where an editor shows a field (none: it keeps the loaded file's value).
enum class PlanFieldGroup {
  kFileOnly,  ///< not edited: bench, devices, gates, mounting ... come from the file
  kTrials,    ///< what the campaign runs: name, azimuths, algorithms, schedule, order, attempts
  kLimits,    ///< the acceptance limits, per algorithm
  kLab,       ///< the bench's place in a lab of benches: bench id, lab store
};

// The implicit move of the json member is noexcept; bugprone-exception-escape does not see through
// its invariant assertion (as campaign_plan.h's SimulationConfig).
struct PlanFieldInfo {  // NOLINT(bugprone-exception-escape)
  std::string path;     ///< from the document's root, as a refusal names it after "campaign.": "durations.fine_s"
  PlanFieldKind kind = PlanFieldKind::kOther;
  std::optional<PlanRange> range;    ///< kNumber, kInteger, kNumberList (each element)
  std::vector<std::string> choices;  ///< kChoice, kChoiceList
  /// The value a plan that omits the field gets, as campaignPlanToJson writes it (null: none,
  /// the field is required or has no value until given).
  nlohmann::json default_value;
  /// Written back only when given (or not at its default): empty is "not given".
  bool optional = false;
  PlanFieldGroup group = PlanFieldGroup::kFileOnly;
  std::string label;  ///< an editor's caption; empty for kFileOnly
  std::string unit;   ///< "s", "deg", "deg/s"; or what an integer counts ("attempts"); may be empty
  std::string hint;   ///< an example, or what empty means, for an empty editor field
  /// What it means, what is allowed and the default, in the words of docs/campaign-plan.md.
  std::string help;
};

/// Every field of the plan in the reader's order; limits appear as one row per algorithm and
/// bound ("limits.fixed.pass_deg").
const std::vector<PlanFieldInfo>& planFields();
/// The field a JSON path names ("campaign.repeats", "durations.fine_s"), or nullptr.
const PlanFieldInfo* findPlanField(const std::string& path);

}  // namespace nf::bench
