// Predicted vs achieved over a statistically powerful simulated campaign (not a unit test: about
// 960 trials, minutes of wall time). Runs a plan (default examples/consistency-campaign.json:
// 6 azimuths x 40 repeats x 4 algorithms, 600 s of fine alignment) through the whole stack at
// speed max without raw recordings, then prints per algorithm:
//  - n, the RMS heading error and its 95 % chi-square band (n degrees of freedom: the errors are
//    zero-mean if the model is right);
//  - the mean of the trials' own predicted true-error sigma (covariance analysis of the motion each
//    trial drove, at its random walk's age), and whether the band contains it;
//  - the mean of the ideal-schedule prediction (what the plan alone predicts), for comparison;
//  - the chi-square of the per-azimuth mean errors against the predicted sigma/sqrt(n_az) (6
//    degrees of freedom for 6 azimuths) and its p-value: a bias at some azimuth would show there.
// Usage: bench_prediction [PLAN] [--db FILE] (a new campaign; the database is kept when --db is given).
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "nf/bench/campaign_plan.h"
#include "nf/bench/campaign_runner.h"
#include "nf/bench/device_session.h"
#include "nf/bench/trial_procedure.h"
#include "nf/database/store.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/statistics.h"

int main(int argc, char** argv) {
  std::string plan_path = NF_EXAMPLES_DIR "/consistency-campaign.json";
  std::string db_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--db" && i + 1 < argc) {
      db_path = argv[++i];
    } else {
      plan_path = a;
    }
  }
  const bool keep = !db_path.empty();
  if (!keep) db_path = (std::filesystem::temp_directory_path() / "nfbench-bench-prediction.db").string();
  try {
    const nf::bench::CampaignPlan plan = nf::bench::loadCampaignPlan(plan_path);
    const nf::est::Parameters params =
        nf::bench::planParameters(plan, std::filesystem::path(plan_path).parent_path().string());
    if (!keep) {
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    }
    nf::db::Store store = nf::db::Store::open(db_path);
    auto session = nf::bench::openDeviceSession(plan, params, ".", true);
    nf::bench::RunOptions options;
    options.record_raw = false;
    int last_reported = 0;
    options.progress = [&](const nf::bench::RunProgress& p) {
      if (p.finished >= last_reported + 48) {
        last_reported = p.finished;
        std::fprintf(stderr, "%d of %d trials finished\n", p.finished, p.total);
      }
    };
    const auto t0 = std::chrono::steady_clock::now();
    const nf::bench::RunSummary s = nf::bench::runCampaign(plan, params, store, *session, options);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    struct Sums {
      int n = 0;
      double sum_sq = 0.0, predicted = 0.0;
      std::map<double, std::pair<int, double>> by_azimuth;  // n, sum of errors
    };
    std::map<std::string, Sums> sums;
    for (const nf::db::FinishedTrial& t : store.finishedTrials(s.campaign_id)) {
      if (!t.result.predicted_sigma_deg) continue;
      Sums& a = sums[t.row.algorithm];
      const double e = t.result.heading_error_deg;
      ++a.n;
      a.sum_sq += e * e;
      a.predicted += *t.result.predicted_sigma_deg;
      auto& az = a.by_azimuth[t.row.azimuth_deg];
      ++az.first;
      az.second += e;
    }
    std::printf("plan %s: %d of %d trials finished in %.0f s wall\n\n", plan_path.c_str(), s.finished_total, s.planned,
                wall);
    std::printf(
        "| algorithm | n | RMS [deg] | 95 %% band [deg] | predicted sigma (trials) [deg] | in band | "
        "ideal-schedule sigma [deg] | chi2 of azimuth means (dof) | p |\n|---|---|---|---|---|---|---|---|---|\n");
    for (const nf::est::Algorithm alg : plan.algorithms) {
      const std::string name(nf::est::algorithmName(alg));
      const Sums& a = sums[name];
      if (a.n == 0) continue;
      const double rms = std::sqrt(a.sum_sq / a.n);
      const nf::est::Interval f = nf::est::rmsConfidenceFactors(a.n, 0.95);
      const double predicted = a.predicted / a.n;
      nf::bench::TrialSpec spec;
      spec.algorithm = alg;
      const double ideal = nf::bench::predictedHeadingSigma(nf::bench::trialSettings(plan, params, spec)) * 180.0 /
                           3.14159265358979323846;
      double chi2 = 0.0;
      for (const auto& [az, v] : a.by_azimuth) {
        const double mean = v.second / v.first;
        chi2 += mean * mean / (predicted * predicted / v.first);
      }
      const auto dof = static_cast<double>(a.by_azimuth.size());
      const double p = 1.0 - nf::est::chiSquareCdf(chi2, dof);
      const bool inside = rms * f.lo <= predicted && predicted <= rms * f.hi;
      std::printf("| %s | %d | %.3f | [%.3f, %.3f] | %.3f | %s | %.3f | %.1f (%.0f) | %.2f |\n", name.c_str(), a.n, rms,
                  rms * f.lo, rms * f.hi, predicted, inside ? "yes" : "NO", ideal, chi2, dof, p);
    }
    if (!keep) {
      store = nf::db::Store::open(":memory:");
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_prediction: %s\n", e.what());
    return 1;
  }
}
