#pragma once
// Private to bench/: the one place where a trial of the bench becomes a row of the store and where
// what the bench wrote into a row is read back (the notes' sample numbers). The two layers name
// their own things (bench::TrialResult, what a run of the procedure gave; db::StoredResult, the
// result columns of a trial row; bench::SeriesPoint and db::SeriesRow), and only this file knows
// both.
#include <cstdint>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/trial_procedure.h"
#include "nf/database/records.h"
#include "nf/hal/imu_source.h"

namespace nf::bench::record_detail {

db::IntegrityCounters integrityCounters(const hal::ImuIntegrity& i);
std::vector<db::SeriesRow> seriesRows(const std::vector<SeriesPoint>& series);
/// The result columns of a finished trial; `predicted_sigma` [rad] from the covariance analysis.
db::StoredResult storedResult(const CampaignPlan& plan, const TrialResult& r, double predicted_sigma,
                              const std::string& started_utc);

}  // namespace nf::bench::record_detail
