// nfbench reprocess: run a stored trial's raw samples through another algorithm or tuning and
// store the new result linked to the original.
#include <cmath>
#include <iomanip>
#include <iostream>

#include "cli_common.h"
#include "commands.h"
#include "nf/bench/campaign_runner.h"
#include "nf/core/units.h"
#include "nf/database/store.h"
#include "nf/estimation/rotation.h"
#include "nf/input/json_input.h"

namespace nf::app {
namespace {

struct ReprocessArgs {
  std::string db;
  long long trial = 0;
  std::string algorithm;
  std::string params;
};

void run(const ReprocessArgs& args) {
  const std::optional<est::Algorithm> algorithm = est::algorithmFromName(args.algorithm);
  if (!algorithm)
    throw std::runtime_error("--algorithm '" + args.algorithm + "' is not one of: " + est::algorithmNameList());
  db::OpenMode mode;
  mode.create_if_missing = false;
  db::Store store = db::Store::open(args.db, mode);
  const std::optional<db::TrialRow> row = store.trial(args.trial);
  if (!row) throw std::runtime_error("--trial " + std::to_string(args.trial) + ": no such trial in " + args.db);
  if (row->status != db::TrialStatus::kFinished) {
    throw std::runtime_error("--trial " + std::to_string(args.trial) + " is " + db::toString(row->status) +
                             ", not finished");
  }
  const std::optional<db::StoredResult> original = store.trialResult(row->id);
  const std::optional<db::CampaignRecord> campaign = store.campaign(row->campaign_id);
  const std::string plan_source = args.db + ": campaign " + std::to_string(row->campaign_id) + " plan";
  const bench::CampaignPlan plan =
      bench::campaignPlanFromStoredJson(input::parseJson(campaign->plan_json, plan_source), plan_source);
  est::Parameters params = bench::planParameters(plan);
  std::string tuning_json;
  if (!args.params.empty()) {
    // The error model and tuning change; the site and schedule stay the trial's.
    const est::Parameters file = bench::loadParameterFile(args.params);
    params.imu = file.imu;
    params.tuning = file.tuning;
    tuning_json = bench::parametersToJson(params).dump();
  }
  bench::TrialSpec spec{row->index, 0, row->azimuth_deg, *algorithm, row->repeat};
  bench::TrialSettings settings = bench::trialSettings(plan, params, spec);
  if (original->reference_source != db::ReferenceSource::kMeanOfTrials) {
    settings.reference_table_heading =
        est::wrapPi((original->reference_heading_deg - row->azimuth_deg) * units::kRadPerDeg);
  }
  const std::vector<est::ImuSample> raw = store.readRecording(row->id);
  if (raw.empty())
    throw std::runtime_error("trial " + std::to_string(row->id) + " has no raw recording (run without --no-raw)");
  const bench::TrialResult r = bench::reprocessTrial(settings, raw, bench::coarseStartSeq(*original));
  if (r.status != bench::RunStatus::kFinished)
    throw std::runtime_error("trial " + std::to_string(row->id) + ": " + r.reason);

  db::DerivedResult derived;
  derived.algorithm = args.algorithm;
  derived.tuning_json = tuning_json;
  derived.result = *original;
  derived.result.final_heading_deg = r.final_heading / units::kRadPerDeg;
  derived.result.heading_sigma_deg = r.heading_sigma / units::kRadPerDeg;
  derived.result.heading_error_deg = r.heading_error ? *r.heading_error / units::kRadPerDeg : 0.0;
  derived.result.converge_time_s = r.converge_time_s;
  derived.result.predicted_sigma_deg = bench::predictedHeadingSigma(settings) / units::kRadPerDeg;
  for (const bench::SeriesPoint& p : r.series) derived.series.push_back({p.t_s, p.table_heading_deg, p.sigma_deg});
  const db::RowId id = store.insertDerivedResult(row->id, derived);
  std::cout << "trial_id,derived_trial_id,algorithm,final_heading_deg,heading_sigma_deg,heading_error_deg\n"
            << row->id << ',' << id << ',' << args.algorithm << ',' << std::setprecision(17)
            << derived.result.final_heading_deg << ',' << derived.result.heading_sigma_deg << ','
            << derived.result.heading_error_deg << '\n';
}

}  // namespace

void addReprocessCommand(CLI::App& app) {
  auto args = std::make_shared<ReprocessArgs>();
  CLI::App* cmd = app.add_subcommand("reprocess", "Run a stored trial's raw data through another algorithm or tuning");
  cmd->add_option("--db", args->db, "SQLite database file")->required();
  cmd->add_option("--trial", args->trial, "Trial id (see nfbench report --format csv --trials)")->required();
  cmd->add_option("--algorithm", args->algorithm, "fixed, two-position, continuous or continuous-ext")->required();
  cmd->add_option("--params", args->params, "Parameter file: its error model and tuning replace the campaign's");
  cmd->callback([args] { run(*args); });
}

}  // namespace nf::app
