// Every file of the fuzz corpora (tests/fuzz/corpus/<target>/) replayed through the reader its
// fuzz target drives: accepted, or refused with one line that names the file. The corpora hold
// the seeds and what libFuzzer kept (minimised), so a reader change that crashes on one of them,
// or starts answering with a generic exception, fails here without running the fuzzer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz_readers.h"

namespace {

namespace fs = std::filesystem;

void replay(const std::string& target, nf::fuzz::Reader reader) {
  const fs::path dir = fs::path(NF_FUZZ_CORPUS_DIR) / target;
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  std::size_t files = 0, refused = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const nf::fuzz::MemoryFile file(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    std::optional<std::string> refusal;
    try {
      refusal = reader(file.path());
    } catch (const std::exception& e) {
      ADD_FAILURE() << entry.path() << ": not the reader's own error: " << e.what();
      continue;
    }
    ++files;
    if (refusal) {
      ++refused;
      EXPECT_TRUE(nf::fuzz::isOneLineRefusal(*refusal, file.path())) << entry.path() << ": " << *refusal;
    }
  }
  // A corpus of seeds only would not exercise the refusals, nor one of refusals only the readers.
  EXPECT_GE(files, 5u) << dir;
  EXPECT_GT(refused, 0u) << dir;
  EXPECT_LT(refused, files) << dir << ": nothing in the corpus is accepted";
}

TEST(FuzzCorpus, Plan) {
  replay("plan", nf::fuzz::readPlan);
}
TEST(FuzzCorpus, Parameters) {
  replay("parameters", nf::fuzz::readParameters);
}
TEST(FuzzCorpus, RegisterProfile) {
  replay("register_profile", nf::fuzz::readRegisterProfile);
}
TEST(FuzzCorpus, ImuFile) {
  replay("imu_file", nf::fuzz::readImu);
}
TEST(FuzzCorpus, RateFile) {
  replay("rate_file", nf::fuzz::readRate);
}

}  // namespace
