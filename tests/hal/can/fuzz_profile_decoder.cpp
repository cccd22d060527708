// libFuzzer target (NF_BUILD_FUZZ): frames of any identifier, length and receive time through the
// profile decoder of a shipped profile and the shared SampleNumbering (fuzz_profile_decoder.h).
// Nothing may crash, and every frame and sample must be accounted for.
#include <cstdio>
#include <cstdlib>

#include "fuzz_profile_decoder.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (const auto wrong = nf::hal::can::fuzz::runProfileDecoder(data, size)) {
    std::fprintf(stderr, "fuzz_profile_decoder: %s\n", wrong->c_str());
    std::abort();
  }
  return 0;
}
