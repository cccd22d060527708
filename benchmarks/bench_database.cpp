// SQLite store throughput: the chunk codec alone, one finished 600 s / 100 Hz trial (60 000 raw
// samples + 600 series points + bus log) per transaction, reading a recording back, and the whole
// paper campaign (120 such trials) into one file. Counters give bytes per trial.
#include <benchmark/benchmark.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "nf/database/imu_recording.h"
#include "nf/database/store.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/parameters.h"

namespace {

constexpr std::size_t kTrialSamples = 60000;  // 600 s at 100 Hz
constexpr std::size_t kSeriesPoints = 600;    // 1 Hz

const std::vector<nf::est::ImuSample>& trialSamples() {
  static const std::vector<nf::est::ImuSample> samples = [] {
    nf::est::SimulationConfig config;
    const nf::est::Parameters p = nf::est::Parameters::reference();
    config.site = p.site;
    config.errors = p.imu;
    config.motion = nf::est::TableMotion::continuous(10.0 * 3.14159265358979323846 / 180.0);
    nf::est::ImuSimulator sim(config, 42);
    std::vector<nf::est::ImuSample> out;
    out.reserve(kTrialSamples);
    for (std::size_t i = 0; i < kTrialSamples; ++i) out.push_back(sim.next());
    return out;
  }();
  return samples;
}

std::string scratchFile(const char* name) {
  const char* base = std::getenv("TMPDIR");
  std::string dir = std::string(base && *base ? base : "/tmp") + "/nfdb-bench-XXXXXX";
  if (::mkdtemp(dir.data()) == nullptr) std::abort();
  return dir + "/" + name;
}

void removeScratch(const std::string& file) {
  std::error_code ec;
  std::filesystem::remove_all(std::filesystem::path(file).parent_path(), ec);
}

nf::db::TrialResultRecord record(nf::db::RowId id) {
  nf::db::TrialResultRecord r;
  r.trial_id = id;
  r.result.final_heading_deg = 12.3;
  r.result.heading_sigma_deg = 0.05;
  r.result.duration_s = 600.0;
  r.result.gates_json = R"({"sigma_deg":{"value":0.05,"max":0.1,"pass":true}})";
  for (std::size_t i = 0; i < kSeriesPoints; ++i) r.series.push_back({double(i + 1), 12.3, 1.0 / double(i + 1)});
  r.raw_samples = trialSamples();
  r.bus_log = nf::db::BusLog{"candump-l", std::vector<std::uint8_t>(1024, 'x')};
  return r;
}

void BM_EncodeTrial(benchmark::State& state) {
  const auto& s = trialSamples();
  const nf::db::RecordingFormat f;
  std::size_t bytes = 0;
  for (auto _ : state) {
    bytes = 0;
    for (std::size_t b = 0; b < s.size(); b += f.chunk_samples) {
      const auto c = nf::db::encodeChunk(s.data() + b, f.chunk_samples, f);
      bytes += c.data.size();
      benchmark::DoNotOptimize(c.data.data());
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.size()));
  state.counters["blob_bytes_per_trial"] = static_cast<double>(bytes);
  state.counters["bytes_per_sample"] = static_cast<double>(bytes) / double(s.size());
}
BENCHMARK(BM_EncodeTrial)->Unit(benchmark::kMillisecond);

void BM_DecodeTrial(benchmark::State& state) {
  const auto& s = trialSamples();
  const nf::db::RecordingFormat f;
  std::vector<nf::db::EncodedChunk> chunks;
  for (std::size_t b = 0; b < s.size(); b += f.chunk_samples)
    chunks.push_back(nf::db::encodeChunk(s.data() + b, f.chunk_samples, f));
  std::vector<nf::est::ImuSample> out;
  for (auto _ : state) {
    out.clear();
    for (const auto& c : chunks) nf::db::decodeChunk(c.data, c.count, c.crc32, f, "bench", out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(s.size()));
}
BENCHMARK(BM_DecodeTrial)->Unit(benchmark::kMillisecond);

// One finished trial per iteration, each in its own transaction, into a growing file.
void BM_FinishTrial(benchmark::State& state) {
  const std::string path = scratchFile("bench.db");
  {
    nf::db::Store store = nf::db::Store::open(path);
    const auto campaign = store.createCampaign({"bench", "{}", "{}", {"bench", "host", "", {}, "", "", "", ""}, {}});
    std::vector<nf::db::PlannedTrial> plan;
    for (int i = 0; i < 2000; ++i) plan.push_back({i, 0.0, "fixed", 0});
    const auto ids = store.insertPlannedTrials(campaign, plan);
    auto rec = record(0);
    std::size_t k = 0;
    for (auto _ : state) {
      if (k == ids.size()) {
        state.SkipWithError("more iterations than planned trials");
        break;
      }
      rec.trial_id = ids[k++];
      store.finishTrial(rec);
    }
    state.counters["file_bytes_per_trial"] =
        static_cast<double>(std::filesystem::file_size(path) +
                            (std::filesystem::exists(path + "-wal") ? std::filesystem::file_size(path + "-wal") : 0)) /
        static_cast<double>(k);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kTrialSamples));
  removeScratch(path);
}
BENCHMARK(BM_FinishTrial)->Unit(benchmark::kMillisecond);

void BM_ReadRecording(benchmark::State& state) {
  const std::string path = scratchFile("bench.db");
  {
    nf::db::Store store = nf::db::Store::open(path);
    const auto campaign = store.createCampaign({"bench", "{}", "{}", {"bench", "host", "", {}, "", "", "", ""}, {}});
    const auto id = store.insertPlannedTrials(campaign, {{0, 0.0, "fixed", 0}})[0];
    store.finishTrial(record(id));
    for (auto _ : state) benchmark::DoNotOptimize(store.readRecording(id).data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kTrialSamples));
  removeScratch(path);
}
BENCHMARK(BM_ReadRecording)->Unit(benchmark::kMillisecond);

// The paper campaign: 120 trials x 60 000 samples (7.2 M) with raw recordings, one file.
void BM_PaperCampaign(benchmark::State& state) {
  double bytes_per_trial = 0.0;
  for (auto _ : state) {
    const std::string path = scratchFile("campaign.db");
    {
      nf::db::Store store = nf::db::Store::open(path);
      const auto campaign = store.createCampaign({"paper", "{}", "{}", {"bench", "host", "", {}, "", "", "", ""}, {}});
      std::vector<nf::db::PlannedTrial> plan;
      for (int i = 0; i < 120; ++i) plan.push_back({i, 0.0, "fixed", 0});
      auto rec = record(0);
      for (const auto id : store.insertPlannedTrials(campaign, plan)) {
        store.markRunning(id, 1);
        rec.trial_id = id;
        store.finishTrial(rec);
      }
    }
    bytes_per_trial = static_cast<double>(std::filesystem::file_size(path)) / 120.0;
    removeScratch(path);
  }
  state.counters["file_bytes_per_trial"] = bytes_per_trial;
  state.SetItemsProcessed(state.iterations() * 120 * static_cast<std::int64_t>(kTrialSamples));
}
BENCHMARK(BM_PaperCampaign)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
