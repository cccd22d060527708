#pragma once
// The body of fuzz_can_frames (libFuzzer, NF_BUILD_FUZZ), shared with the corpus replay in
// test_can_resync so the corpus runs through exactly what the fuzzer ran: any bytes, cut into
// 16-byte struct can_frame records (received 10 ms apart), go through decodeFrame and the native
// SampleAssembler with a reorder depth of size mod 5; the remainder is parsed as an SLCAN line and
// a candump line. Returns what was wrong, or nullopt: every record counted once (frames, unknown or
// error frames), every delivered sample counted in `samples`, no sample numbered past 2^63 (a
// number that wrapped below sample 0), no parsed frame longer than CAN_MAX_DLEN.
#include <linux/can.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <string>

#include "nf/hal/can/candump.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/slcan.h"

namespace nf::hal::can::fuzz {

inline std::optional<std::string> runCanFrames(const std::uint8_t* data, std::size_t size) {
  SampleAssembler assembler(100.0, static_cast<unsigned>(size % 5));
  const std::size_t records = size / sizeof(struct can_frame);
  std::uint64_t popped = 0;
  auto take = [&]() -> std::optional<std::string> {
    while (auto s = assembler.pop()) {
      ++popped;
      if (s->seq >= (std::uint64_t{1} << 63)) return "sample numbered " + std::to_string(s->seq) + ", below 0 wrapped";
    }
    return std::nullopt;
  };
  for (std::size_t i = 0; i < records; ++i) {
    struct can_frame f;
    std::memcpy(&f, data + i * sizeof f, sizeof f);
    DecodedFrame d;
    decodeFrame(f, d);
    assembler.push(f, 0.01 * static_cast<double>(i));
    if (auto e = take()) return e;
  }
  assembler.flush();
  if (auto e = take()) return e;
  const ImuIntegrity& c = assembler.integrity();
  if (c.frames + c.unknown_frames + c.error_frames != records) {
    return std::to_string(records) + " records, but " + std::to_string(c.frames) + " frames + " +
           std::to_string(c.unknown_frames) + " unknown + " + std::to_string(c.error_frames) + " error frames";
  }
  if (c.samples != popped)
    return std::to_string(c.samples) + " samples counted, " + std::to_string(popped) + " delivered";
  const std::string rest(reinterpret_cast<const char*>(data) + records * sizeof(struct can_frame),
                         size - records * sizeof(struct can_frame));
  struct can_frame f;
  std::string error, iface;
  double t;
  if (parseSlcanFrame(rest, f, error) && f.len > CAN_MAX_DLEN)
    return "an SLCAN frame of " + std::to_string(f.len) + " bytes";
  if (parseCandumpLine(rest, f, t, iface, error) && f.len > CAN_MAX_DLEN) {
    return "a candump frame of " + std::to_string(f.len) + " bytes";
  }
  return std::nullopt;
}

}  // namespace nf::hal::can::fuzz
