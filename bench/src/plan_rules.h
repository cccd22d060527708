#pragma once
// Private to bench/src: the campaign plan's field table (plan_fields.cpp) and the rules of the
// fields whose reading is more than a type and a range (plan_rules.cpp), which the table names.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/core/enum_names.h"
#include "plan_reader.h"

namespace nf::bench::plan_detail {

inline constexpr EnumNames<TurntableKind, 2> kTurntableKindNames = {
    {{TurntableKind::kSimulated, "simulated"}, {TurntableKind::kModbus, "modbus"}}};
inline constexpr EnumNames<ImuKind, 4> kImuKindNames = {{{ImuKind::kSimulated, "simulated"},
                                                         {ImuKind::kSocketCan, "socketcan"},
                                                         {ImuKind::kSlcan, "slcan"},
                                                         {ImuKind::kCandump, "candump"}}};
inline constexpr EnumNames<OrderMode, 3> kOrderModeNames = {{{OrderMode::kInterleaved, "interleaved"},
                                                             {OrderMode::kShuffled, "shuffled"},
                                                             {OrderMode::kSequential, "sequential"}}};
inline constexpr EnumNames<Verdict, 3> kVerdictNames = {
    {{Verdict::kPass, "pass"}, {Verdict::kMarginal, "marginal"}, {Verdict::kFail, "fail"}}};
static_assert(namesAreUnique(kTurntableKindNames) && namesAreUnique(kImuKindNames) && namesAreUnique(kOrderModeNames) &&
              namesAreUnique(kVerdictNames));

/// Each acceptance limit, pass_deg and marginal_deg, of every algorithm.
inline constexpr Range kLimitRange{0.0, 180.0, true, false};

inline bool uses(const CampaignPlan& plan, est::Algorithm a) {
  return std::find(plan.algorithms.begin(), plan.algorithms.end(), a) != plan.algorithms.end();
}

/// The table: every field of the plan, in the order they are read and listed in "known:".
const std::vector<Field>& fields();

// --- Fields whose reading is more than a type and a range (plan_rules.cpp). ---

void readImuConnection(const ObjectReader& in, const std::string& key, ImuKind owner, std::string& target,
                       ImuKind kind);
void readName(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readSurveyedHeading(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readBitrate(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readSpeed(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readInlineParameters(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readAzimuths(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readAlgorithms(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readLimits(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readBenchId(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readPublishTo(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readLatch(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void readRtuBaud(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
// plan_units.cpp
void readUnits(const ObjectReader& in, const std::string& key, CampaignPlan& plan);
void writeUnits(const CampaignPlan& plan, json& o, const std::string& key);

// --- Cross-field rules, each run after the last field it reads. ---

void checkModbusUrlGiven(const ObjectReader& in, const CampaignPlan& plan);
void checkBursts(const ObjectReader& in, const CampaignPlan& plan);
void checkTurntableUrl(const ObjectReader& in, const CampaignPlan& plan);
void checkFlipInsideFine(const ObjectReader& in, const CampaignPlan& plan);
void checkWholeTurnInFine(const ObjectReader& in, const CampaignPlan& plan);
void checkImuInterface(const ObjectReader& in, const CampaignPlan& plan);
void checkImuPort(const ObjectReader& in, const CampaignPlan& plan);
/// The devices' kinds against each other and the reference: only known once all are read.
void checkDevices(const ObjectReader& root, const CampaignPlan& plan);

}  // namespace nf::bench::plan_detail
