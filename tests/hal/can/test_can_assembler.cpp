// SampleAssembler: reassembly and the integrity counters for each kind of bus fault
// (docs/can-imu-protocol.md §7).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "nf/hal/can/codec.h"
#ifdef NF_NATIVE_PROFILE
#include "nf/hal/can/profile_codec.h"
#endif

namespace nf::hal::can {
namespace {

using Frames = std::array<struct can_frame, kFramesPerSample>;

est::ImuSample sampleFor(std::uint64_t seq) {
  est::ImuSample s;
  s.seq = seq;
  for (int i = 0; i < 3; ++i) {
    s.dtheta[i] = 1e-6 * static_cast<double>(seq) + 1e-7 * i;
    s.dv[i] = -1e-4 * static_cast<double>(seq) + 1e-5 * i;
  }
  return s;
}

class AssemblerTest : public ::testing::Test {
 protected:
  Frames encode(std::uint64_t seq) { return enc_.encode(sampleFor(seq)); }
  void push(const Frames& f) {
    for (const auto& x : f) a_.push(x, t_ += 0.001);
  }
  std::vector<std::uint64_t> drain() {
    std::vector<std::uint64_t> seqs;
    while (auto s = a_.pop()) seqs.push_back(s->seq);
    return seqs;
  }
  SampleEncoder enc_;
#ifdef NF_NATIVE_PROFILE
  // test_can_assembler_profile: the native IMU profile's ProfileDecoder passes the same suite.
  static const ImuProfile& profile() {
    static const ImuProfile p = loadImuProfile(NF_NATIVE_PROFILE);
    return p;
  }
  ProfileDecoder a_{profile()};
#else
  SampleAssembler a_{100.0};
#endif
  double t_ = 0.0;
};

TEST_F(AssemblerTest, CleanStreamDeliversEverySampleWithItsValuesAndTime) {
  for (std::uint64_t k = 0; k < 50; ++k) push(encode(k));
  std::uint64_t k = 0;
  while (auto s = a_.pop()) {
    const est::ImuSample truth = sampleFor(k);
    EXPECT_EQ(s->seq, k);
    EXPECT_DOUBLE_EQ(s->t, static_cast<double>(k + 1) / 100.0);
    EXPECT_DOUBLE_EQ(s->dt, 0.01);
    EXPECT_LE((s->dtheta - truth.dtheta).cwiseAbs().maxCoeff(), kDthetaLsb);
    EXPECT_LE((s->dv - truth.dv).cwiseAbs().maxCoeff(), kDvLsb);
    ++k;
  }
  EXPECT_EQ(k, 50u);
  const ImuIntegrity& i = a_.integrity();
  EXPECT_EQ(i.frames, 300u);
  EXPECT_EQ(i.samples, 50u);
  EXPECT_EQ(i.dropped_samples + i.duplicated_samples + i.out_of_order_samples + i.incomplete_samples + i.crc_errors +
                i.bad_dlc + i.rolling_counter_errors,
            0u);
}

TEST_F(AssemblerTest, MissingSamplesCountAsDroppedAndTheRestStillArrives) {
  for (std::uint64_t k = 0; k < 20; ++k) {
    const Frames f = encode(k);
    if (k == 5 || k == 6 || k == 11) continue;  // lost on the bus after encoding
    push(f);
  }
  a_.flush();
  const auto seqs = drain();
  EXPECT_EQ(seqs.size(), 17u);
  for (std::size_t i = 1; i < seqs.size(); ++i) EXPECT_LT(seqs[i - 1], seqs[i]);
  EXPECT_EQ(a_.integrity().dropped_samples, 3u);
  EXPECT_EQ(a_.integrity().incomplete_samples, 0u);
  // The encoder ran for the lost samples, so each ID's rolling counter jumps twice (5-6, 11).
  EXPECT_EQ(a_.integrity().rolling_counter_errors, 2u * kFramesPerSample);
}

TEST_F(AssemblerTest, ALostFrameMakesItsSampleIncomplete) {
  for (std::uint64_t k = 0; k < 10; ++k) {
    Frames f = encode(k);
    for (unsigned i = 0; i < kFramesPerSample; ++i) {
      if (k == 4 && i == 3) continue;
      a_.push(f[i], t_ += 0.001);
    }
  }
  a_.flush();
  const auto seqs = drain();
  EXPECT_EQ(seqs.size(), 9u);
  EXPECT_EQ(std::count(seqs.begin(), seqs.end(), 4u), 0);
  EXPECT_EQ(a_.integrity().incomplete_samples, 1u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
  EXPECT_EQ(a_.integrity().rolling_counter_errors, 1u);
}

TEST_F(AssemblerTest, SwappedSamplesAreDeliveredInOrderAndCountedOnce) {
  std::vector<Frames> f;
  for (std::uint64_t k = 0; k < 10; ++k) f.push_back(encode(k));
  for (std::uint64_t k : {0, 1, 3, 2, 4, 5, 6, 7, 8, 9}) push(f[k]);
  const auto seqs = drain();
  ASSERT_EQ(seqs.size(), 10u);
  for (std::uint64_t k = 0; k < 10; ++k) EXPECT_EQ(seqs[k], k);
  EXPECT_EQ(a_.integrity().out_of_order_samples, 1u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
}

TEST_F(AssemblerTest, ASampleLaterThanTheReorderWindowIsDroppedThenCountedLate) {
  std::vector<Frames> f;
  for (std::uint64_t k = 0; k < 10; ++k) f.push_back(encode(k));
  for (std::uint64_t k : {0, 2, 3, 4, 5, 6, 1, 7, 8, 9}) push(f[k]);  // 1 arrives 5 samples late
  const auto seqs = drain();
  EXPECT_EQ(seqs.size(), 9u);
  EXPECT_EQ(a_.integrity().dropped_samples, 1u);
  EXPECT_EQ(a_.integrity().out_of_order_samples, 1u);
}

TEST_F(AssemblerTest, RepeatedSamplesAndFramesCountOncePerSample) {
  std::vector<Frames> f;
  for (std::uint64_t k = 0; k < 6; ++k) f.push_back(encode(k));
  push(f[0]);
  push(f[1]);
  push(f[1]);  // whole sample again after delivery
  push(f[2]);
  a_.push(f[3][0], 1.0);
  a_.push(f[3][0], 1.0);  // one frame twice before the sample completes
  for (unsigned i = 1; i < kFramesPerSample; ++i) a_.push(f[3][i], 1.0);
  push(f[4]);
  push(f[5]);
  const auto seqs = drain();
  EXPECT_EQ(seqs.size(), 6u);
  EXPECT_EQ(a_.integrity().duplicated_samples, 2u);
  EXPECT_EQ(a_.integrity().rolling_counter_errors, 0u);  // repeats are duplicates, not counter faults
}

TEST_F(AssemblerTest, CrcAndDlcFaultsAreCountedAndTheirSamplesIncomplete) {
  for (std::uint64_t k = 0; k < 10; ++k) {
    Frames f = encode(k);
    if (k == 2) f[0].data[kCrcByte] ^= 0x01;
    if (k == 7) f[5].len = 7;
    push(f);
  }
  a_.flush();
  EXPECT_EQ(drain().size(), 8u);
  const ImuIntegrity& i = a_.integrity();
  EXPECT_EQ(i.crc_errors, 1u);
  EXPECT_EQ(i.bad_dlc, 1u);
  EXPECT_EQ(i.incomplete_samples, 2u);
  EXPECT_EQ(i.frames, 60u);
}

TEST_F(AssemblerTest, SixteenBitCounterUnwrapsAcrossItsWrap) {
  for (std::uint64_t k = 65530; k < 65546; ++k) push(encode(k));
  const auto seqs = drain();
  ASSERT_EQ(seqs.size(), 16u);
  EXPECT_EQ(seqs.front(), 65530u);
  EXPECT_EQ(seqs.back(), 65545u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
}

TEST_F(AssemblerTest, ImuRestartResynchronisesAfterEightSamples) {
  for (std::uint64_t k = 0; k < 200; ++k) push(encode(k));
  SampleEncoder rebooted;  // a fresh IMU: counters and rolling counters from 0 again
  for (std::uint64_t k = 0; k < 50; ++k) {
    for (const auto& f : rebooted.encode(sampleFor(k))) a_.push(f, t_ += 0.001);
  }
  a_.flush();
  const auto seqs = drain();
  ASSERT_EQ(seqs.size(), 200u + 42u);
  EXPECT_EQ(seqs[199], 199u);
  EXPECT_EQ(seqs[200], 8u);  // the first 8 samples of the new epoch were the evidence
  EXPECT_EQ(seqs.back(), 49u);
  EXPECT_EQ(a_.integrity().out_of_order_samples, 8u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
}

TEST_F(AssemblerTest, StatusFrameIsKeptAsLastStatus) {
  ImuStatusReport s;
  s.temperature_c = 31.5;
  s.bit_flags = kBitStartup;
  s.sample_counter = 99;
  a_.push(enc_.encodeStatus(s), 0.0);
  ASSERT_TRUE(a_.lastStatus());
  EXPECT_DOUBLE_EQ(a_.lastStatus()->temperature_c, 31.5);
  EXPECT_EQ(a_.lastStatus()->bit_flags, kBitStartup);
  EXPECT_EQ(a_.lastStatus()->sample_counter, 99u);
  EXPECT_EQ(a_.integrity().samples, 0u);
}

TEST_F(AssemblerTest, ReceiveTimingGivesMaxGapAndJitter) {
  // Samples arrive 10 ms apart except one 30 ms gap: jitter over 9 intervals = sqrt(0.02^2 / 9).
  double t = 0.0;
  for (std::uint64_t k = 0; k < 10; ++k) {
    t += k == 5 ? 0.03 : 0.01;
    for (const auto& f : encode(k)) a_.push(f, t);
  }
  EXPECT_NEAR(a_.integrity().max_gap_s, 0.03, 1e-12);
  EXPECT_NEAR(a_.integrity().jitter_rms_s, 0.02 / 3.0, 1e-12);
}

}  // namespace
}  // namespace nf::hal::can
