// libFuzzer target (NF_BUILD_FUZZ): any bytes, cut into 16-byte struct can_frame records, go
// through decodeFrame and the SampleAssembler; the remainder is parsed as an SLCAN line and a
// candump line. Nothing may crash, and the assembler must account for every record.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "nf/hal/can/candump.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/slcan.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace nf::hal::can;
  SampleAssembler assembler(100.0, static_cast<unsigned>(size % 5));
  const std::size_t records = size / sizeof(struct can_frame);
  for (std::size_t i = 0; i < records; ++i) {
    struct can_frame f;
    std::memcpy(&f, data + i * sizeof f, sizeof f);
    DecodedFrame d;
    decodeFrame(f, d);
    assembler.push(f, 0.01 * static_cast<double>(i));
    while (assembler.pop()) {
    }
  }
  assembler.flush();
  while (assembler.pop()) {
  }
  const auto& c = assembler.integrity();
  if (c.frames + c.unknown_frames + c.error_frames != records) std::abort();
  const std::string rest(reinterpret_cast<const char*>(data) + records * sizeof(struct can_frame),
                         size - records * sizeof(struct can_frame));
  struct can_frame f;
  std::string error, iface;
  double t;
  if (parseSlcanFrame(rest, f, error) && f.len > CAN_MAX_DLEN) std::abort();
  if (parseCandumpLine(rest, f, t, iface, error) && f.len > CAN_MAX_DLEN) std::abort();
  return 0;
}
