// libFuzzer target (NF_BUILD_FUZZ): any bytes as a file for readRegisterProfile (fuzz_readers.h). Accepted or
// refused with the one-line error naming the file; anything else (a crash, another exception, a
// message of several lines or without the file) is a finding.
#include <cstdio>
#include <cstdlib>

#include "fuzz_readers.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const nf::fuzz::MemoryFile file(data, size);
  const std::optional<std::string> refusal = nf::fuzz::readRegisterProfile(file.path());
  if (refusal && !nf::fuzz::isOneLineRefusal(*refusal, file.path())) {
    std::fprintf(stderr, "not a one-line refusal naming %s: %s\n", file.path().c_str(), refusal->c_str());
    std::abort();
  }
  return 0;
}
