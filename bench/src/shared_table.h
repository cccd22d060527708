#pragma once
// Private to bench/src/trial_procedure.cpp: one table under several units' trials (runUnitsTrial).
#include <functional>
#include <vector>

#include "nf/bench/trial_procedure.h"

namespace nf::bench::trial_detail {

/// Runs `run` for every unit on a thread of its own, each with its own view of `table`: the
/// table's m-th command sent once by the first unit to reach it, status polls shared (or each
/// unit's own, options.share_polls false), the stop and heartbeat-off once every unit has left.
using RunUnit = std::function<TrialResult(UnitTrial& unit, hal::Turntable& table)>;
std::vector<TrialResult> runSharedTable(std::vector<UnitTrial>& units, hal::Turntable& table,
                                        const UnitsTrialOptions& options, const RunUnit& run);

}  // namespace nf::bench::trial_detail
