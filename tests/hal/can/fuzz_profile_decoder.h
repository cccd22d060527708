#pragma once
// The body of fuzz_profile_decoder (libFuzzer, NF_BUILD_FUZZ), shared with the corpus replay in
// test_can_profile_counter so the corpus runs through exactly what the fuzzer ran. The bytes pick
// a shipped profile (as shipped, or with its sample counter cut to 8 bits, under or without the
// wider status counter) and a reorder depth, then give frames with their receive-time steps:
//
//   byte 0: profile (mod kFuzzProfiles), byte 1: reorder depth (mod 5), then records of
//   [can_id: 4 bytes LE][len: 1][rx step: 1 (255: a receive time of 0, else +step * 0.25 ms)]
//   [len bytes of payload, at most 64]
//
// Frames go through ProfileDecoder and so through the shared SampleNumbering. Returns what was
// wrong, or nullopt: every record counted once (frames, unknown or error frames), every delivered
// sample finite and counted in `samples`.
#include <linux/can.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"

namespace nf::hal::can::fuzz {

inline constexpr std::size_t kFuzzProfiles = 5;

inline const std::vector<ImuProfile>& fuzzProfiles() {
  static const std::vector<ImuProfile> profiles = [] {
    const std::string dir = std::string(NF_SOURCE_DIR) + "/examples/imu-profiles/";
    std::vector<ImuProfile> p;
    p.push_back(loadImuProfile(dir + "nfbench-native.json"));
    p.push_back(loadImuProfile(dir + "j1939-imu.json"));
    p.push_back(loadImuProfile(dir + "float-imu.json"));
    // 8-bit counters: the receive-time reconciliation (j1939) and the status counter's periods
    // (native, 32 bits in IMU_STATUS), as loadImuProfile would set them from "bits": 8.
    p.push_back(p[1]);
    p.back().counter_bits = 8;
    p.push_back(p[0]);
    p.back().counter_bits = 8;
    return p;
  }();
  return profiles;
}

inline std::optional<std::string> runProfileDecoder(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return std::nullopt;
  const ImuProfile& profile = fuzzProfiles()[data[0] % kFuzzProfiles];
  ProfileDecoder decoder(profile, data[1] % 5);
  std::size_t at = 2, records = 0;
  std::uint64_t popped = 0;
  double rx = 1.7e9;
  auto take = [&]() -> std::optional<std::string> {
    while (auto s = decoder.pop()) {
      ++popped;
      if (!s->dtheta.allFinite() || !s->dv.allFinite() || !std::isfinite(s->t) || !(s->dt > 0.0)) {
        return "sample " + std::to_string(s->seq) + " is not finite";
      }
    }
    return std::nullopt;
  };
  while (at + 6 <= size) {
    canid_t id = 0;
    std::memcpy(&id, data + at, 4);
    const std::size_t len = std::min<std::size_t>(data[at + 4], CANFD_MAX_DLEN);
    const std::uint8_t step = data[at + 5];
    at += 6;
    const std::size_t have = std::min(len, size - at);
    rx = step == 255 ? 0.0 : rx + 0.25e-3 * step;
    if (have <= CAN_MAX_DLEN && (step & 1) == 0) {
      struct can_frame f;
      std::memset(&f, 0, sizeof f);
      f.can_id = id;
      f.len = static_cast<std::uint8_t>(have);
      std::memcpy(f.data, data + at, have);
      decoder.push(f, rx);
    } else {
      struct canfd_frame f;
      std::memset(&f, 0, sizeof f);
      f.can_id = id;
      f.len = static_cast<std::uint8_t>(have);
      std::memcpy(f.data, data + at, have);
      decoder.pushFd(f, rx);
    }
    at += have;
    ++records;
    if (auto e = take()) return e;
  }
  decoder.flush();
  if (auto e = take()) return e;
  const ImuIntegrity& c = decoder.integrity();
  if (c.frames + c.unknown_frames + c.error_frames != records) {
    return std::to_string(records) + " records, but " + std::to_string(c.frames) + " frames + " +
           std::to_string(c.unknown_frames) + " unknown + " + std::to_string(c.error_frames) + " error frames";
  }
  if (c.samples != popped) {
    return std::to_string(c.samples) + " samples counted, " + std::to_string(popped) + " delivered";
  }
  std::uint64_t listed = 0;
  for (const auto& slot : c.unknown_ids) listed += slot.count;
  if (listed > c.unknown_frames) return "unknown_ids list more frames than unknown_frames counts";
  return std::nullopt;
}

}  // namespace nf::hal::can::fuzz
