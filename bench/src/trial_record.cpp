#include "trial_record.h"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "nf/bench/campaign_runner.h"
#include "nf/core/units.h"
#include "nf/estimation/rotation.h"
#include "nf/input/json_input.h"

namespace nf::bench {
namespace record_detail {

namespace {
// The trial's timing record in the store's units; a figure that is not a number is not stored.
db::TimingColumns timingColumns(const TimingRecord& t) {
  constexpr double kMsPerS = 1.0 / units::kMillisecond;
  const auto finite = [](double v) { return std::isfinite(v) ? std::optional<double>(v) : std::nullopt; };
  db::TimingColumns c;
  c.method = t.method;
  c.poll_rtt_median_ms = finite(t.poll_rtt_median_s * kMsPerS);
  c.poll_rtt_p99_ms = finite(t.poll_rtt_p99_s * kMsPerS);
  c.poll_rtt_jitter_ms = finite(t.poll_rtt_jitter_s * kMsPerS);
  c.poll_spikes = static_cast<std::int64_t>(t.poll_spikes);
  c.imu_clock_ppm = finite(t.imu_clock_rate_error / units::kPartsPerMillion);
  c.imu_clock_resyncs = static_cast<std::int64_t>(t.imu_clock_resyncs);
  c.angle_residual_deg = finite(t.angle_residual_rad * units::kDegPerRad);
  c.timing_cost_deg = finite(t.heading_cost_rad * units::kDegPerRad);
  return c;
}
}  // namespace
namespace {

std::string gatesJson(const std::vector<GateResult>& gates) {
  nlohmann::json j = nlohmann::json::array();
  for (const GateResult& g : gates) {
    j.push_back({{"name", g.name}, {"passed", g.passed}, {"value", g.value}, {"limit", g.limit}, {"detail", g.detail}});
  }
  return j.dump();
}

}  // namespace

db::IntegrityCounters integrityCounters(const hal::ImuIntegrity& i) {
  db::IntegrityCounters c;
  c.frames = static_cast<std::int64_t>(i.frames);
  c.samples = static_cast<std::int64_t>(i.samples);
  c.dropped = static_cast<std::int64_t>(i.dropped_samples);
  c.duplicated = static_cast<std::int64_t>(i.duplicated_samples);
  c.out_of_order = static_cast<std::int64_t>(i.out_of_order_samples);
  c.crc_errors = static_cast<std::int64_t>(i.crc_errors);
  c.bad_dlc = static_cast<std::int64_t>(i.bad_dlc);
  c.gaps = static_cast<std::int64_t>(i.dropped_samples + i.incomplete_samples);
  c.bad_lines = static_cast<std::int64_t>(i.bad_lines);
  c.max_gap_s = i.max_gap_s;
  c.jitter_rms_s = i.jitter_rms_s;
  return c;
}

std::vector<db::SeriesRow> seriesRows(const std::vector<SeriesPoint>& series) {
  std::vector<db::SeriesRow> out;
  out.reserve(series.size());
  for (const SeriesPoint& p : series) out.push_back({p.t_s, p.table_heading_deg, p.sigma_deg});
  return out;
}

db::StoredResult storedResult(const CampaignPlan& plan, const TrialResult& r, double predicted_sigma,
                              const std::string& started_utc) {
  db::StoredResult out;
  out.final_heading_deg = r.final_heading / units::kRadPerDeg;
  out.heading_sigma_deg = r.heading_sigma / units::kRadPerDeg;
  out.reference_source = plan.bench.reference;
  if (r.reference_table_heading && r.heading_error) {
    out.reference_heading_deg =
        est::wrapTwoPi(*r.reference_table_heading + (r.final_heading - r.table_heading)) / units::kRadPerDeg;
    out.heading_error_deg = *r.heading_error / units::kRadPerDeg;
  } else {
    // Mean of trials: scored when the report is made (scoreTrials); stored as the estimate itself.
    out.reference_heading_deg = out.final_heading_deg;
    out.heading_error_deg = 0.0;
  }
  out.converge_time_s = r.converge_time_s;
  out.predicted_sigma_deg = predicted_sigma / units::kRadPerDeg;
  out.integrity = integrityCounters(r.integrity);
  out.started_utc = started_utc;
  out.duration_s = r.imu_end_t - r.imu_start_t;
  out.gates_json = gatesJson(r.gates);
  out.timing = timingColumns(r.timing);
  // Where coarse and fine alignment started in the raw record, so reprocessing and the Allan
  // curves cut the record the same way the live trial did.
  out.notes = nlohmann::json{{"coarse_start_seq", r.coarse_start_seq}, {"fine_start_seq", r.fine_start_seq}}.dump();
  return out;
}

}  // namespace record_detail

std::uint64_t coarseStartSeq(const db::StoredResult& result) {
  try {
    const nlohmann::json j = input::parseJson(result.notes, "trial notes");
    return j.at("coarse_start_seq").get<std::uint64_t>();
  } catch (const std::exception&) {
    throw std::runtime_error("trial result has no coarse_start_seq in its notes (not recorded by nfbench run)");
  }
}

}  // namespace nf::bench
