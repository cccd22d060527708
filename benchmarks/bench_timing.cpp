// Heading bias and RMS per algorithm against the lab's timing without a latch (docs/bench.md
// "Timing without a latch"): the simulated rig with a controller that has no latch registers,
// Modbus latency and jitter, the IMU's clock off the host's, at several rotation rates; each
// configuration with the polls placed on the IMU clock ("timed") and on the last sample read
// ("uncompensated"), against the latched rig. Prints one table row per configuration.
// Usage: bench_timing [--trials N] [--fine S] [--quick] [--only TEXT]   (run it under `nice -n 10`)
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_factory.h"
#include "nf/bench/device_session.h"
#include "nf/bench/trial_procedure.h"
#include "nf/core/units.h"
#include "nf/estimation/statistics.h"

namespace {

using namespace nf;

struct Lab {
  const char* name;
  bool latch;
  double latency_ms;  // each leg's mean: the encoder is read this long after the request
  double jitter_ms;   // each leg's standard deviation
  double ppm;
  double rate_deg_s;
  double spike_probability = 0.0;  // per request, one leg + spike_ms
  double spike_ms = 0.0;
  int rtu_baud = 0;  // 0: TCP
};

struct Stats {
  double bias_deg = 0.0;
  double rms_deg = 0.0;
  double sd_deg = 0.0;
  int n = 0;
  int refused = 0;
  double cost_deg = 0.0;
  double residual_deg = 0.0;
  double clock_ppm = 0.0;
  double z_rms = 0.0;  // RMS of error / predicted σ (the timing's cost in it)
};

Stats run(const bench::CampaignPlan& base, const Lab& lab, bool place, int trials, nf::est::Algorithm algorithm) {
  bench::CampaignPlan plan = base;
  plan.rotation_rate_deg_s = lab.rate_deg_s;
  plan.algorithms = {algorithm};
  const est::Parameters params = bench::planParameters(plan, ".");
  Stats st;
  double sum = 0.0, sum_sq = 0.0;
  for (int k = 0; k < trials; ++k) {
    bench::TrialSpec spec;
    spec.index = k;
    spec.algorithm = algorithm;
    spec.azimuth_deg = plan.azimuths_deg[static_cast<std::size_t>(k) % plan.azimuths_deg.size()];
    bench::SimulatedRigConfig c = bench::simulatedRigConfig(plan, params, spec, 1);
    c.driver = bench::TurntableUse::kTrial;
    c.timing.latch = lab.latch;
    c.timing.request = {lab.latency_ms * 1e-3, lab.jitter_ms * 1e-3};
    c.timing.response = {lab.latency_ms * 1e-3, lab.jitter_ms * 1e-3};
    c.timing.imu_clock_offset_ppm = lab.ppm;
    c.timing.spike_probability = lab.spike_probability;
    c.timing.spike_s = lab.spike_ms * 1e-3;
    c.timing.rtu_baud = lab.rtu_baud;
    c.timing.can_latency_s = 0.0002;
    c.timing.can_jitter_s = 0.001;
    bench::SimulatedRig rig(c);
    bench::TrialSettings s = bench::trialSettings(plan, params, spec);
    s.record_raw = false;
    s.record_east_gyro = false;
    s.reference_table_heading = plan.bench.table_heading_deg * units::kRadPerDeg;
    s.place_polls_on_imu_clock = place;
    s.max_timing_share = 0.0;  // measure every trial; the gate is counted apart
    const bench::TrialResult r = bench::runTrial(s, rig.turntable(), rig.imu());
    if (r.status != bench::RunStatus::kFinished || !r.heading_error) {
      std::fprintf(stderr, "trial %d of %s failed: %s\n", k, lab.name, r.cause.detail.c_str());
      continue;
    }
    const double e = *r.heading_error * units::kDegPerRad;
    sum += e;
    sum_sq += e * e;
    ++st.n;
    const double predicted = bench::predictedHeadingSigma(s);
    if (r.timing.heading_cost_rad > 0.5 * predicted) ++st.refused;
    st.cost_deg += r.timing.heading_cost_rad * units::kDegPerRad;
    st.residual_deg += r.timing.angle_residual_rad * units::kDegPerRad;
    const double z = *r.heading_error / bench::predictedHeadingSigma(s, r);
    st.z_rms += z * z;
    st.clock_ppm += r.timing.imu_clock_rate_error * 1e6;
  }
  if (st.n > 0) {
    st.bias_deg = sum / st.n;
    st.rms_deg = std::sqrt(sum_sq / st.n);
    st.sd_deg = st.n > 1 ? std::sqrt(std::max(0.0, (sum_sq - st.n * st.bias_deg * st.bias_deg) / (st.n - 1))) : 0.0;
    st.cost_deg /= st.n;
    st.residual_deg /= st.n;
    st.clock_ppm /= st.n;
    st.z_rms = std::sqrt(st.z_rms / st.n);
  }
  return st;
}

}  // namespace

int main(int argc, char** argv) {
  int trials = 12;
  double fine_s = 600.0;
  bool quick = false;
  std::string only;  // run only the labs whose name contains this
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--trials" && i + 1 < argc) trials = std::atoi(argv[++i]);
    if (a == "--fine" && i + 1 < argc) fine_s = std::atof(argv[++i]);
    if (a == "--only" && i + 1 < argc) only = argv[++i];
    if (a == "--quick") quick = true;
  }
  bench::CampaignPlan plan = bench::campaignPlanFromJson(
      nlohmann::json{{"name", "timing"},
                     {"azimuths_deg", {0.0, 60.0, 120.0, 180.0, 240.0, 300.0}},
                     {"bench", {{"table_heading_deg", 37.0}}},
                     {"durations", {{"settle_s", 2.0}, {"coarse_s", 60.0}, {"fine_s", fine_s}}},
                     {"algorithms", {"continuous"}},
                     {"devices", {{"simulation", {{"seed", 2026}}}}}});
  std::vector<Lab> labs = {
      {"latched, 10 deg/s", true, 20.0, 5.0, 50.0, 10.0},
      {"no latch, 20 +- 5 ms, 50 ppm, 10 deg/s", false, 20.0, 5.0, 50.0, 10.0},
  };
  if (!quick) {
    // The hardest first: jitter, then the high rate; the rest after.
    labs.push_back({"no latch, 20 +- 15 ms, 50 ppm, 10 deg/s", false, 20.0, 15.0, 50.0, 10.0});
    labs.push_back({"no latch, 0 ms, 0 ppm, 10 deg/s", false, 0.0, 0.0, 0.0, 10.0});
    labs.push_back({"no latch, 50 +- 5 ms, 50 ppm, 10 deg/s", false, 50.0, 5.0, 50.0, 10.0});
    labs.push_back({"no latch, 20 +- 5 ms, 100 ppm, 10 deg/s", false, 20.0, 5.0, 100.0, 10.0});
    labs.push_back(
        {"no latch, 20 +- 5 ms, 2 % spikes of 100 ms, 50 ppm, 10 deg/s", false, 20.0, 5.0, 50.0, 10.0, 0.02, 100.0});
    labs.push_back(
        {"no latch, RTU 19200 baud + 5 +- 2 ms, 50 ppm, 10 deg/s", false, 5.0, 2.0, 50.0, 10.0, 0.0, 0.0, 19200});
    labs.push_back({"latched, 45 deg/s", true, 20.0, 5.0, 50.0, 45.0});
    labs.push_back({"no latch, 20 +- 5 ms, 50 ppm, 45 deg/s", false, 20.0, 5.0, 50.0, 45.0});
    labs.push_back({"no latch, 20 +- 15 ms, 100 ppm, 45 deg/s", false, 20.0, 15.0, 100.0, 45.0});
    labs.push_back({"latched, 5 deg/s", true, 20.0, 5.0, 50.0, 5.0});
    labs.push_back({"no latch, 20 +- 5 ms, 50 ppm, 5 deg/s", false, 20.0, 5.0, 50.0, 5.0});
  }
  // --only: the labs whose name holds the text, and the latched lab at each of their rates (the
  // ratio column's reference).
  if (!only.empty()) {
    std::vector<Lab> kept;
    for (const Lab& lab : labs) {
      bool wanted = std::string(lab.name).find(only) != std::string::npos;
      if (lab.latch) {
        for (const Lab& other : labs) {
          wanted = wanted || (!other.latch && other.rate_deg_s == lab.rate_deg_s &&
                              std::string(other.name).find(only) != std::string::npos);
        }
      }
      if (wanted) kept.push_back(lab);
    }
    labs = kept;
  }
  // Latched RMS per (rate, algorithm), for the ratio column: the same trial seeds draw the same
  // sensor noise, so the ratio compares like with like.
  std::map<std::pair<double, int>, double> latched_rms;
  std::printf(
      "| lab | algorithm | polls | n | bias deg (± s.e.) | RMS deg [90 %% band] | RMS / latched | cost deg | "
      "residual deg | clock ppm | RMS of error/σ [90 %% band] | refused at 50 %% |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Lab& lab : labs) {
    for (est::Algorithm a : {est::Algorithm::kContinuous, est::Algorithm::kContinuousExt}) {
      for (bool place : {true, false}) {
        if (lab.latch && !place) continue;
        const Stats st = run(plan, lab, place, trials, a);
        // 90 % bands from chi-square with n degrees of freedom: of the RMS around its estimate, and
        // of the RMS of error/σ were σ the trial's true spread (1 inside the band: σ covers).
        const double n = st.n;
        const double q_lo = est::chiSquareQuantile(0.05, n) / n;
        const double q_hi = est::chiSquareQuantile(0.95, n) / n;
        const std::pair<double, int> key{lab.rate_deg_s, static_cast<int>(a)};
        if (lab.latch) latched_rms[key] = st.rms_deg;
        const auto base_it = latched_rms.find(key);
        const double ratio = base_it != latched_rms.end() ? st.rms_deg / base_it->second : std::nan("");
        std::printf(
            "| %s | %s | %s | %d | %+.4f ± %.4f | %.4f [%.4f, %.4f] | %.2f | %.4f | %.4f | %.1f | %.2f [%.2f, %.2f] | "
            "%d/%d |\n",
            lab.name, std::string(est::algorithmName(a)).c_str(),
            lab.latch ? "latch" : (place ? "timed" : "uncompensated"), st.n, st.bias_deg,
            st.n > 0 ? st.sd_deg / std::sqrt(n) : 0.0, st.rms_deg, st.rms_deg / std::sqrt(q_hi),
            st.rms_deg / std::sqrt(q_lo), ratio, st.cost_deg, st.residual_deg, st.clock_ppm, st.z_rms, std::sqrt(q_lo),
            std::sqrt(q_hi), st.refused, st.n);
        std::fflush(stdout);
      }
    }
  }
  return 0;
}
