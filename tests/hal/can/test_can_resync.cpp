// SampleAssembler's absolute numbering from the status frame's 32-bit counter
// (docs/can-imu-protocol.md §7 "Absolute sample numbers"): joining a running stream, an IMU
// restart, a bus-off, the 16- and 32-bit wraps, and what each counts.
#include <gtest/gtest.h>

#include <linux/can/error.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/candump.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/sim_imu.h"
#ifdef NF_NATIVE_PROFILE
#include "nf/hal/can/profile_codec.h"
#else
#include "fuzz_can_frames.h"
#endif

namespace nf::hal::can {
namespace {

#ifdef NF_NATIVE_PROFILE
// test_can_resync_profile: the native IMU profile's ProfileDecoder, whose 16-bit sample counter is
// narrower than its status message's 32-bit one, must number as the native receiver does.
const ImuProfile& nativeProfile() {
  static const ImuProfile p = loadImuProfile(NF_NATIVE_PROFILE);
  return p;
}
#endif

struct Delivered {
  std::uint64_t seq;
  double t;
  bool provisional;
};

// The frames an IMU sends for samples [first, last): six data frames each, and after every sample
// whose counter + 1 is a multiple of 100 (1 s at 100 Hz) the status frame naming it (§5).
std::vector<struct can_frame> stream(SampleEncoder& enc, std::uint64_t first, std::uint64_t last) {
  std::vector<struct can_frame> frames;
  for (std::uint64_t k = first; k < last; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dtheta.setConstant(1e-7);
    for (const auto& f : enc.encode(s)) frames.push_back(f);
    if ((k + 1) % 100 == 0) {
      ImuStatusReport st;
      st.sample_counter = static_cast<std::uint32_t>(k);
      frames.push_back(enc.encodeStatus(st));
    }
  }
  return frames;
}

struct can_frame errorFrame(canid_t error_class) {
  struct can_frame f;
  std::memset(&f, 0, sizeof f);
  f.can_id = CAN_ERR_FLAG | error_class;
  f.len = CAN_ERR_DLC;
  return f;
}

class ResyncTest : public ::testing::Test {
 protected:
  // Push frames [from, end) and pop after each one, as a reader keeping up with the bus does.
  void feed(const std::vector<struct can_frame>& frames, std::size_t from = 0) {
    for (std::size_t i = from; i < frames.size(); ++i) {
      a_.push(frames[i], t_ += 0.001);
      drain();
    }
  }
  void drain() {
    while (auto s = a_.pop()) got_.push_back({s->seq, s->t, s->seq_provisional});
  }
#ifdef NF_NATIVE_PROFILE
  ProfileDecoder a_{nativeProfile()};
#else
  SampleAssembler a_{100.0};
#endif
  std::vector<Delivered> got_;
  double t_ = 0.0;
};

constexpr std::uint64_t kJoin = 1000000;  // 15 * 65536 + 16960: the 16-bit counter says 16960

TEST_F(ResyncTest, JoiningMidStreamTakesTheAbsoluteNumberFromTheFirstStatusFrame) {
  SampleEncoder imu;
  const auto frames = stream(imu, kJoin, kJoin + 300);
  // Join in the middle of sample kJoin + 7: its first three frames went by before we listened.
  const std::size_t skip = 7 * kFramesPerSample + 3;
  feed(frames, skip);
  a_.flush();
  drain();
  // kJoin + 7 is partial (counted incomplete); kJoin + 8 .. kJoin + 299 arrive.
  ASSERT_EQ(got_.size(), 292u);
  std::size_t provisional = 0;
  for (std::size_t i = 0; i < got_.size(); ++i) {
    const std::uint64_t truth = kJoin + 8 + i;
    if (got_[i].provisional) {
      // Before the first status (after sample kJoin + 99): right within the 16-bit counter only.
      ++provisional;
      EXPECT_LT(truth, kJoin + 100);
      EXPECT_EQ(got_[i].seq, truth - 15 * 65536);
    } else {
      EXPECT_EQ(got_[i].seq, truth) << i;
      EXPECT_DOUBLE_EQ(got_[i].t, static_cast<double>(truth + 1) / 100.0);
    }
  }
  EXPECT_EQ(provisional, 92u);  // kJoin + 8 .. kJoin + 99, handed out before the status came
  const ImuIntegrity& in = a_.integrity();
  EXPECT_EQ(in.provisional_samples, 92u);
  EXPECT_EQ(in.samples, 292u);
  EXPECT_EQ(in.incomplete_samples, 1u);
  EXPECT_EQ(in.dropped_samples, 0u);
  EXPECT_EQ(in.resyncs, 0u);
  EXPECT_EQ(in.rolling_counter_errors, 0u);
}

TEST_F(ResyncTest, SamplesNotYetReadWhenTheStatusArrivesAreRenumbered) {
  SampleEncoder imu;
  const auto frames = stream(imu, kJoin + 50, kJoin + 150);
  for (const auto& f : frames) a_.push(f, t_ += 0.001);  // nobody reads until the status is in
  drain();
  ASSERT_EQ(got_.size(), 100u);
  for (std::size_t i = 0; i < got_.size(); ++i) {
    EXPECT_EQ(got_[i].seq, kJoin + 50 + i);
    EXPECT_FALSE(got_[i].provisional);
  }
  EXPECT_EQ(a_.integrity().provisional_samples, 0u);
}

TEST_F(ResyncTest, AStatusFrameBeforeAnyDataNumbersTheFirstSample) {
  SampleEncoder imu;
  const auto frames = stream(imu, kJoin + 90, kJoin + 120);
  // The first frame heard is the status after sample kJoin + 99.
  const std::size_t status_at = 10 * kFramesPerSample;
  ASSERT_EQ(frames[status_at].can_id, kIdStatus);
  feed(frames, status_at);
  ASSERT_EQ(got_.size(), 20u);
  EXPECT_EQ(got_.front().seq, kJoin + 100);
  EXPECT_FALSE(got_.front().provisional);
  EXPECT_EQ(a_.integrity().provisional_samples, 0u);
}

TEST_F(ResyncTest, AnImuRestartIsNumberedAgainFromItsNextStatus) {
  SampleEncoder imu;
  feed(stream(imu, kJoin, kJoin + 200));
  SampleEncoder rebooted;  // counters from 0 again
  feed(stream(rebooted, 0, 250));
  a_.flush();
  drain();
  // 200 before; after the restart the first 8 samples are the evidence (out of order), 8 .. 249 follow.
  ASSERT_EQ(got_.size(), 200u + 242u);
  EXPECT_EQ(got_[199].seq, kJoin + 199);
  EXPECT_FALSE(got_[199].provisional);
  EXPECT_EQ(got_[200].seq, 8u);
  EXPECT_TRUE(got_[200].provisional);  // no status since the restart yet
  EXPECT_EQ(got_.back().seq, 249u);
  EXPECT_FALSE(got_.back().provisional);
  const ImuIntegrity& in = a_.integrity();
  EXPECT_EQ(in.resyncs, 1u);
  EXPECT_EQ(in.out_of_order_samples, 8u);
  EXPECT_EQ(in.provisional_samples, 100u + 92u);  // kJoin .. kJoin + 99 at the start, 8 .. 99 after
  EXPECT_EQ(in.dropped_samples, 0u);
}

TEST_F(ResyncTest, AStatusCounterGoingBackwardsRenumbersTheStream) {
  // The data frames' 16-bit counter runs on, but the status counter falls back three blocks: the
  // IMU restarted at a counter the 16-bit one cannot tell apart. The status is the truth.
  SampleEncoder imu;
  feed(stream(imu, kJoin, kJoin + 150));
  const std::uint64_t back = 3 * 65536;
  for (std::uint64_t k = kJoin + 150; k < kJoin + 250; ++k) {
    est::ImuSample s;
    s.seq = k;
    for (const auto& f : imu.encode(s)) a_.push(f, t_ += 0.001);
    if ((k + 1) % 100 == 0) {
      ImuStatusReport st;
      st.sample_counter = static_cast<std::uint32_t>(k - back);
      a_.push(imu.encodeStatus(st), t_ += 0.001);
    }
    drain();
  }
  ASSERT_EQ(got_.size(), 250u);
  EXPECT_EQ(got_[199].seq, kJoin + 199);  // the status after kJoin + 199 renumbers the samples after it
  EXPECT_EQ(got_[200].seq, kJoin + 200 - back);
  EXPECT_EQ(got_.back().seq, kJoin + 249 - back);
  EXPECT_FALSE(got_.back().provisional);
  EXPECT_EQ(a_.integrity().resyncs, 1u);
}

TEST_F(ResyncTest, ABusOffLongerThanTheSixteenBitCounterIsBridgedByTheNextStatus) {
  SampleEncoder imu;
  feed(stream(imu, kJoin, kJoin + 150));
  a_.push(errorFrame(CAN_ERR_BUSOFF), t_ += 0.001);
  // 200000 samples (more than three 16-bit wraps) pass while the controller is off the bus.
  const std::uint64_t lost = 200000;
  (void)stream(imu, kJoin + 150, kJoin + 150 + lost);  // sent meanwhile: its rolling counters moved on
  const auto after = stream(imu, kJoin + 150 + lost, kJoin + 150 + lost + 200);
  feed(after);
  a_.flush();
  drain();
  ASSERT_EQ(got_.size(), 150u + 200u);
  EXPECT_EQ(got_[149].seq, kJoin + 149);
  // Until the status after kJoin + 150 + lost + 49, the guess assumes the shortest outage.
  EXPECT_TRUE(got_[150].provisional);
  EXPECT_EQ(got_[150].seq % 65536, (kJoin + 150 + lost) % 65536);
  EXPECT_EQ(got_.back().seq, kJoin + 150 + lost + 199);
  EXPECT_FALSE(got_.back().provisional);
  const ImuIntegrity& in = a_.integrity();
  EXPECT_EQ(in.error_frames, 1u);
  EXPECT_EQ(in.resyncs, 1u);
  EXPECT_EQ(in.dropped_samples, lost);            // the outage, in whole: guess plus the blocks the status showed
  EXPECT_EQ(in.rolling_counter_errors, 0u);       // the bus-off is the event, not every ID's jump
  EXPECT_EQ(in.provisional_samples, 100u + 50u);  // kJoin .. kJoin + 99, then the 50 after the outage
}

TEST_F(ResyncTest, AnErrorFrameThatIsNotABusOffKeepsTheNumbering) {
  SampleEncoder imu;
  const auto frames = stream(imu, kJoin, kJoin + 300);
  feed({frames.begin(), frames.begin() + 150 * 7});
  a_.push(errorFrame(CAN_ERR_ACK), t_ += 0.001);
  feed(frames, 150 * 7);
  a_.flush();
  drain();
  ASSERT_EQ(got_.size(), 300u);
  EXPECT_EQ(got_.back().seq, kJoin + 299);
  EXPECT_EQ(a_.integrity().error_frames, 1u);
  EXPECT_EQ(a_.integrity().resyncs, 0u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
}

TEST_F(ResyncTest, NumbersRunOnAcrossTheSixteenAndThirtyTwoBitWraps) {
  SampleEncoder imu;
  const std::uint64_t wrap32 = 1ull << 32;
  // Joined 250 samples before the 32-bit status counter wraps (also a 16-bit wrap).
  feed(stream(imu, wrap32 - 250, wrap32 + 250));
  ASSERT_EQ(got_.size(), 500u);
  std::size_t provisional = 0;
  for (std::size_t i = 0; i < got_.size(); ++i) {
    if (got_[i].provisional) {
      ++provisional;
      continue;
    }
    EXPECT_EQ(got_[i].seq, wrap32 - 250 + i) << i;
  }
  EXPECT_EQ(provisional, 54u);  // 2^32 - 250 .. 2^32 - 197, whose status comes first
  EXPECT_EQ(got_.back().seq, wrap32 + 249);
  EXPECT_DOUBLE_EQ(got_.back().t, static_cast<double>(wrap32 + 250) / 100.0);
  EXPECT_EQ(a_.integrity().resyncs, 0u);
  EXPECT_EQ(a_.integrity().dropped_samples, 0u);
}

// fuzz_profile_decoder's two hangs of the profile decoder, met by both receivers: a status after a
// bus-off that numbers the new epoch's first samples behind the delivery point, and a status heard
// first that would number the first sample before 0. The native assembler did not hang on them, but
// its delivery point wrapped below sample 0 (or it delivered sample 2^64 - 1), and every sample
// after that looked far older than it: thrown away as out of order until a false restart.
TEST_F(ResyncTest, AStatusNumberingANewEpochBehindTheDeliveryPointResumesAtItsOwnSamples) {
  SampleEncoder imu;
  feed(stream(imu, 100, 200));
  a_.push(errorFrame(CAN_ERR_BUSOFF), t_ += 0.001);
  // The IMU restarted while its controller was off the bus: counters from 10 again, and the status
  // after its second sample says they are 10 and 11, behind the delivery point (200).
  SampleEncoder rebooted;
  auto send = [&](std::uint64_t k) {
    est::ImuSample s;
    s.seq = k;
    for (const auto& f : rebooted.encode(s)) a_.push(f, t_ += 0.001);
    if (k == 11 || (k + 1) % 100 == 0) {
      ImuStatusReport st;
      st.sample_counter = static_cast<std::uint32_t>(k);
      a_.push(rebooted.encodeStatus(st), t_ += 0.001);
    }
    drain();
  };
  for (std::uint64_t k = 10; k < 300; ++k) send(k);
  a_.flush();
  drain();
  ASSERT_EQ(got_.size(), 100u + 290u);
  for (std::size_t i = 0; i < 100; ++i) EXPECT_EQ(got_[i].seq, 100 + i);
  for (std::size_t i = 100; i < got_.size(); ++i) {
    EXPECT_EQ(got_[i].seq, 10 + (i - 100)) << i;
    EXPECT_FALSE(got_[i].provisional) << i;
  }
  const ImuIntegrity& in = a_.integrity();
  EXPECT_EQ(in.samples, 390u);
  EXPECT_EQ(in.out_of_order_samples, 0u);
  EXPECT_EQ(in.resyncs, 1u);  // the bus-off; the status behind it is no second one
}

TEST_F(ResyncTest, AStatusHeardFirstThatWouldNumberTheFirstSampleBeforeZeroIsNotBelieved) {
  // The status names sample 0, and the first data after it has counter 0xFFFF: sample -1 by it.
  SampleEncoder imu;
  ImuStatusReport st;
  st.sample_counter = 0;
  a_.push(imu.encodeStatus(st), t_ += 0.001);
  // More than half the 16-bit counter's period, where a number near 2^64 turned the steps back.
  const std::uint64_t count = 40000;
  for (std::uint64_t k = 0; k < count; ++k) {
    est::ImuSample s;
    s.seq = (0xFFFF + k) & 0xFFFF;
    for (const auto& f : imu.encode(s)) a_.push(f, t_ += 0.0001);
    drain();
  }
  a_.flush();
  drain();
  ASSERT_EQ(got_.size(), count);
  for (std::size_t i = 0; i < got_.size(); ++i) {
    // Numbered by the 16-bit counter, provisional: the status that named a later sample is not
    // believed for an earlier one, and no status came since.
    ASSERT_EQ(got_[i].seq, 0xFFFF + i) << i;
    EXPECT_TRUE(got_[i].provisional);
  }
  const ImuIntegrity& in = a_.integrity();
  EXPECT_EQ(in.out_of_order_samples, 0u);
  EXPECT_EQ(in.resyncs, 0u);
  EXPECT_EQ(in.dropped_samples, 0u);
}

}  // namespace
}  // namespace nf::hal::can

namespace nf::hal::can {
namespace {

// The simulated IMU started at counter 1e6 writes a candump log; a receiver that missed its first
// frames replays the rest through CanImuSource and gets the IMU's absolute numbers and times.
TEST(ResyncThroughALog, ASimulatedImuAtCounterOneMillionJoinedLate) {
  const std::string path = ::testing::TempDir() + "resync_join.log";
  constexpr std::uint64_t kSamples = 400;
  {
    CandumpSinkIo sink(path);
    SimImuConfig cfg;
    cfg.max_samples = kSamples;
    cfg.first_counter = kJoin;
    std::uint64_t k = 0;
    SimImu imu(
        sink,
        [&] {
          est::ImuSample s;
          s.seq = k++;
          s.t = static_cast<double>(s.seq + 1) / 100.0;
          s.dt = 0.01;
          s.dtheta.setConstant(2e-7);
          sink.setFrameTime(1700000000.0 + s.t);
          return s;
        },
        cfg);
    imu.run();
    sink.writer().flush();
  }
  // Drop the first 250 frames (41 samples and 4 frames of the next: no status among them).
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  in.close();
  ASSERT_GT(lines.size(), kSamples * kFramesPerSample);
  const std::string late = path + ".late";
  {
    std::ofstream out(late);
    for (std::size_t i = 250; i < lines.size(); ++i) out << lines[i] << '\n';
  }
#ifdef NF_NATIVE_PROFILE
  CanImuSource source(std::make_unique<CandumpReplayIo>(late), std::make_unique<ProfileDecoder>(nativeProfile()),
                      100.0);
#else
  CanImuSource source(std::make_unique<CandumpReplayIo>(late), 100.0);
#endif
  est::ImuSample s;
  std::vector<est::ImuSample> got;
  while (source.read(s, 0.0) == ReadStatus::kSample) got.push_back(s);
  ASSERT_EQ(got.size(), kSamples - 42);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::uint64_t truth = kJoin + 42 + i;
    if (got[i].seq_provisional) {
      EXPECT_LT(truth, kJoin + 100);
      continue;
    }
    EXPECT_EQ(got[i].seq, truth);
    EXPECT_DOUBLE_EQ(got[i].t, static_cast<double>(truth + 1) / 100.0);
  }
  EXPECT_EQ(got.back().seq, kJoin + kSamples - 1);
  const ImuIntegrity integrity = source.integrity();
  EXPECT_EQ(integrity.incomplete_samples, 1u);  // the sample the log begins in the middle of
  EXPECT_EQ(integrity.dropped_samples, 0u);
  EXPECT_LE(integrity.provisional_samples, 58u);  // at most kJoin + 42 .. kJoin + 99
  ASSERT_TRUE(source.lastStatus());
  EXPECT_EQ(source.lastStatus()->sample_counter, kJoin + 399);
}

}  // namespace
}  // namespace nf::hal::can

#ifndef NF_NATIVE_PROFILE
namespace nf::hal::can {
namespace {

// The corpus of fuzz_can_frames, replayed in every build through the fuzzer's own body: among its
// files the native receiver's forms of fuzz_profile_decoder's two hangs (the tests above).
TEST(NativeAssemblerFuzzCorpus, EveryFileIsAccountedFor) {
  std::size_t files = 0;
  for (const std::filesystem::directory_entry& entry : std::filesystem::directory_iterator(NF_CAN_FRAMES_CORPUS_DIR)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto wrong = fuzz::runCanFrames(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    EXPECT_FALSE(wrong) << entry.path() << ": " << wrong.value_or("");
    ++files;
  }
  EXPECT_GE(files, 2u);
}

}  // namespace
}  // namespace nf::hal::can
#endif
