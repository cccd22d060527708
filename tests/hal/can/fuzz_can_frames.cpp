// libFuzzer target (NF_BUILD_FUZZ): any bytes as struct can_frame records through decodeFrame and
// the native SampleAssembler, the rest as an SLCAN and a candump line (fuzz_can_frames.h). Nothing
// may crash or hang, and the assembler must account for every record.
#include <cstdio>
#include <cstdlib>

#include "fuzz_can_frames.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (const auto wrong = nf::hal::can::fuzz::runCanFrames(data, size)) {
    std::fprintf(stderr, "fuzz_can_frames: %s\n", wrong->c_str());
    std::abort();
  }
  return 0;
}
