#pragma once
// Shared helpers of the database tests: a scratch directory, file snapshots, seeded IMU data and
// complete trial records.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "nf/database/store.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/parameters.h"

namespace nf::db::testing {

/// A fresh directory under $TMPDIR (or /tmp), removed with everything in it (permissions restored
/// first, so a test that made it read-only still cleans up).
class ScratchDir {
 public:
  ScratchDir() {
    const char* base = std::getenv("TMPDIR");
    std::string tmpl = std::string(base && *base ? base : "/tmp") + "/nfdb-XXXXXX";
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::permissions(path_, std::filesystem::perms::owner_all, ec);
    for (auto it = std::filesystem::recursive_directory_iterator(path_, ec);
         it != std::filesystem::recursive_directory_iterator(); it.increment(ec)) {
      std::filesystem::permissions(it->path(), std::filesystem::perms::owner_all, std::filesystem::perm_options::add,
                                   ec);
    }
    std::filesystem::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

inline std::vector<char> readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void writeBytes(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// Bytes and modification time of a file, to prove a refused open wrote nothing.
struct FileSnapshot {
  std::vector<char> bytes;
  std::int64_t mtime_ns = 0;
  bool operator==(const FileSnapshot& o) const { return bytes == o.bytes && mtime_ns == o.mtime_ns; }
};

inline FileSnapshot snapshot(const std::string& path) {
  struct stat st {};
  ::stat(path.c_str(), &st);
  return {readBytes(path), static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

/// Seeded simulator samples of the reference IMU on a table turning at `rate_deg_s`.
inline std::vector<nf::est::ImuSample> simulatedSamples(std::size_t count, std::uint64_t seed,
                                                        double rate_deg_s = 10.0) {
  nf::est::SimulationConfig config;
  const nf::est::Parameters p = nf::est::Parameters::reference();
  config.site = p.site;
  config.errors = p.imu;
  config.motion = nf::est::TableMotion::continuous(rate_deg_s * 3.14159265358979323846 / 180.0, 0.3);
  config.table_heading = 0.7;
  nf::est::ImuSimulator sim(config, seed);
  std::vector<nf::est::ImuSample> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) out.push_back(sim.next());
  return out;
}

inline NewCampaign sampleCampaign(const std::string& name = "bench A") {
  NewCampaign c;
  c.name = name;
  c.plan_json = R"({"azimuths_deg":[0,90],"algorithms":["fixed"],"repeats":2})";
  c.parameters_json = R"({"imu":"reference"})";
  c.provenance.nfbench_version = "v0.1.0-42-gdeadbee";
  c.provenance.host = "bench-pc";
  c.provenance.started_utc = "2026-12-13T10:00:00.000Z";
  c.provenance.devices = {{"turntable", "sim tcp://127.0.0.1:1502"}, {"imu", "sim CAN IMU serial 7"}};
  return c;
}

inline std::vector<PlannedTrial> samplePlan(int n) {
  std::vector<PlannedTrial> plan;
  for (int i = 0; i < n; ++i) {
    plan.push_back({i, 90.0 * (i % 4), i % 2 == 0 ? "fixed" : "continuous", i / 4});
  }
  return plan;
}

/// A complete record whose every value depends on `k`, so a read-back can be checked exactly.
inline TrialResultRecord sampleRecord(RowId trial_id, int k, std::size_t samples = 1500, std::size_t series = 60) {
  TrialResultRecord r;
  r.trial_id = trial_id;
  StoredResult& res = r.result;
  res.final_heading_deg = 40.0 + 0.01 * k;
  res.heading_sigma_deg = 0.05 + 0.001 * k;
  res.reference_heading_deg = 40.0;
  res.reference_source = ReferenceSource::kTruth;
  res.heading_error_deg = 0.01 * k;
  if (k % 3 != 0) res.converge_time_s = 100.0 + k;
  res.predicted_sigma_deg = 0.07;
  res.integrity = {1000 + k, 900 + k, 1, 2, 3, 4, 5, 6, 0.25, 1e-4, 70 + k};
  res.started_utc = "2026-12-13T10:00:00.000Z";
  res.finished_utc = "2026-12-13T10:10:00.000Z";
  res.duration_s = 600.0;
  res.gates_json = R"({"sigma_deg":{"value":0.05,"max":0.1,"pass":true}})";
  res.notes = "trial " + std::to_string(k);
  for (std::size_t i = 0; i < series; ++i) {
    const double t = static_cast<double>(i + 1);
    r.series.push_back({t, 40.0 + k + 1.0 / t, 10.0 / t});
  }
  r.raw_samples = simulatedSamples(samples, 1000 + static_cast<std::uint64_t>(k));
  r.recording_format.chunk_samples = 600;
  r.bus_log = BusLog{"candump-l", std::vector<std::uint8_t>{'(', '1', ')', ' ', 'c', 'a', 'n', '0'}};
  r.events = {{"", "info", "trial " + std::to_string(k) + " done"}};
  return r;
}

}  // namespace nf::db::testing
