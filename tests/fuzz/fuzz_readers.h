#pragma once
// The readers the fuzz targets drive, shared with test_fuzz_corpus so the corpus is replayed
// through exactly the code the fuzzer ran. Each reader gets a path (the bytes are put in an
// anonymous memory file first, so the file guard runs too) and returns the reader's refusal, or
// nullopt when the input was accepted. Any other exception escapes: that is a finding.
#include <sys/mman.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include "../bench/config_error_check.h"
#include "nf/bench/campaign_plan.h"
#include "nf/bench/imu_file.h"
#include "nf/bench/parameter_file.h"
#include "nf/bench/rate_file.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/modbus/register_profile.h"

namespace nf::fuzz {

/// An anonymous in-memory regular file holding `data`, reachable as path().
class MemoryFile {
 public:
  MemoryFile(const std::uint8_t* data, std::size_t size) : fd_(::memfd_create("nf-fuzz", MFD_CLOEXEC)) {
    if (fd_ < 0) throw std::logic_error("memfd_create failed");
    std::size_t done = 0;
    while (done < size) {
      const ssize_t n = ::write(fd_, data + done, size - done);
      if (n <= 0) throw std::logic_error("write to memfd failed");
      done += static_cast<std::size_t>(n);
    }
  }
  ~MemoryFile() { ::close(fd_); }
  MemoryFile(const MemoryFile&) = delete;
  MemoryFile& operator=(const MemoryFile&) = delete;
  std::string path() const { return "/proc/self/fd/" + std::to_string(fd_); }

 private:
  int fd_;
};

using Reader = std::optional<std::string> (*)(const std::string& path);

inline std::optional<std::string> readPlan(const std::string& path) {
  try {
    const bench::CampaignPlan plan = bench::loadCampaignPlan(path);
    // What the runner does next with an accepted plan: its canonical JSON.
    (void)bench::campaignPlanToJson(plan).dump();
  } catch (const bench::ConfigError& e) {
    // The field an editor marks must be the one the message names, or one inside it (a field of
    // the inline parameter document); one that disagrees would mark the wrong widget.
    const std::string disagreement = bench::testing::fieldDisagreement(e, path);
    if (!disagreement.empty()) throw std::logic_error(disagreement);
    return e.what();
  }
  return std::nullopt;
}

inline std::optional<std::string> readParameters(const std::string& path) {
  try {
    (void)bench::parametersToJson(bench::loadParameterFile(path)).dump();
  } catch (const bench::ConfigError& e) {
    return e.what();
  }
  return std::nullopt;
}

inline std::optional<std::string> readRegisterProfile(const std::string& path) {
  try {
    (void)hal::modbus::RegisterProfile::load(path).toJson();
  } catch (const hal::HalError& e) {
    if (e.kind() != hal::HalErrorKind::kConfig) throw;
    return e.what();
  }
  return std::nullopt;
}

inline std::optional<std::string> readImu(const std::string& path) {
  std::optional<std::string> strict;
  try {
    (void)bench::readImuFile(path);
  } catch (const bench::ImuFileError& e) {
    strict = e.what();
  }
  try {
    bench::ImuReadOptions lenient;
    lenient.allow_gaps = true;
    const bench::ImuFileData data = bench::readImuFile(path, lenient);
    (void)data.metadata.tableMotion();
  } catch (const bench::ImuFileError& e) {
    return e.what();
  }
  return strict;
}

/// The project's refusal: one line, naming the file first.
inline bool isOneLineRefusal(const std::string& message, const std::string& path) {
  return !message.empty() && message.find('\n') == std::string::npos && message.rfind(path, 0) == 0;
}

/// The same bytes as a text column and as raw float64 (a file is one or the other): accepted when
/// either reader accepts it; a refusal of either that is not the one-line form is returned first.
inline std::optional<std::string> readRate(const std::string& path) {
  std::optional<std::string> text, binary;
  try {
    (void)bench::readTextColumn(path, {1});
    (void)bench::readTextColumn(path, {3});
  } catch (const bench::RateFileError& e) {
    text = e.what();
  }
  try {
    (void)bench::readBinaryFloat64(path);
  } catch (const bench::RateFileError& e) {
    binary = e.what();
  }
  for (const auto& m : {text, binary}) {
    if (m && !isOneLineRefusal(*m, path)) return m;
  }
  return text && binary ? text : std::nullopt;
}

}  // namespace nf::fuzz
