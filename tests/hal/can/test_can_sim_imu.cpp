// The simulated IMU through real frames: SimWorld -> SimImu -> transport -> CanImuSource equals
// the world's own samples, and each injected fault shows up in the integrity counters.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <poll.h>

#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "nf/hal/can/can_imu_source.h"
#ifdef NF_NATIVE_PROFILE
#include "nf/hal/can/profile_codec.h"
#endif
#include "nf/hal/can/candump.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/can/slcan.h"
#include "nf/hal/hal_error.h"

namespace nf::hal::can {
namespace {

constexpr double kDeg = 0.017453292519943295;

// The decoder the source reads through: the native receiver, or (test_can_sim_imu_profile) the
// native IMU profile's ProfileDecoder, which must pass the same suite.
std::unique_ptr<FrameDecoder> decoderUnderTest() {
#ifdef NF_NATIVE_PROFILE
  static const ImuProfile profile = loadImuProfile(NF_NATIVE_PROFILE);
  return std::make_unique<ProfileDecoder>(profile);
#else
  return std::make_unique<SampleAssembler>(100.0);
#endif
}

struct Link {
  std::unique_ptr<FdFrameIo> imu_end, bench_end;
  Link() {
    int fds[2];
    if (socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds) != 0) throw std::runtime_error("socketpair");
    // A modest queue keeps the emulator's lead over the consumer small (ARCHITECTURE: IMU time).
    const int bytes = 64 * 1024;
    setsockopt(fds[0], SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes);
    imu_end = std::make_unique<FdFrameIo>(fds[0], "sim IMU end");
    bench_end = std::make_unique<FdFrameIo>(fds[1], "bench end");
  }
};

sim::SimWorldConfig rotatingWorld() {
  sim::SimWorldConfig c = sim::SimWorldConfig::reference(11);
  c.table_heading = 37.0 * kDeg;
  return c;
}

void spinUp(sim::SimWorld& w) {
  w.withTable([](sim::TableModel& t) { return t.commandRate(20.0 * kDeg); });
}

TEST(SimImuOverSocketpair, SixtySecondsOfWorldSamplesArriveUnchangedWithinTheResolution) {
  sim::SimWorld world(rotatingWorld());
  sim::SimWorld truth(rotatingWorld());  // same config and seed: the same samples
  spinUp(world);
  spinUp(truth);
  Link link;
  SimImuConfig cfg;
  cfg.max_samples = 6000;
  cfg.temperature_c = 41.25;
  SimImu imu(*link.imu_end, SimImu::fromWorld(world), cfg);
  CanImuSource source(*link.bench_end, decoderUnderTest(), 100.0);
  imu.start();
  Eigen::Vector3d sum_err_a = Eigen::Vector3d::Zero(), sum_err_v = Eigen::Vector3d::Zero();
  std::uint64_t n = 0;
  est::ImuSample s;
  double max_a = 0, max_v = 0;
  while (source.read(s, 10.0) == ReadStatus::kSample) {
    const est::ImuSample t = truth.nextSample();
    ASSERT_EQ(s.seq, t.seq);
    ASSERT_DOUBLE_EQ(s.t, t.t);
    ASSERT_NEAR(s.dt, t.dt, 1e-12);  // the world's dt is a difference of times (ulp of t ~ 1e-14), ours 1/rate
    const Eigen::Vector3d ea = s.dtheta - t.dtheta, ev = s.dv - t.dv;
    max_a = std::max(max_a, ea.cwiseAbs().maxCoeff());
    max_v = std::max(max_v, ev.cwiseAbs().maxCoeff());
    sum_err_a += ea;
    sum_err_v += ev;
    ++n;
  }
  imu.join();
  EXPECT_EQ(imu.error(), "");
  EXPECT_EQ(n, 6000u);
  EXPECT_LE(max_a, kDthetaLsb * (1 + 1e-6));
  EXPECT_LE(max_v, kDvLsb * (1 + 1e-6));
  // The integrated angle keeps no quantisation drift: within LSB/2 (+ summation round-off).
  EXPECT_LE(sum_err_a.cwiseAbs().maxCoeff(), 0.5 * kDthetaLsb + 1e-13);
  EXPECT_LE(sum_err_v.cwiseAbs().maxCoeff(), 0.5 * kDvLsb + 1e-12);
  const ImuIntegrity i = source.integrity();
  EXPECT_EQ(i.samples, 6000u);
  EXPECT_EQ(i.frames, 6000u * 6 + 60);  // + one status frame per second
  EXPECT_EQ(i.dropped_samples + i.duplicated_samples + i.out_of_order_samples + i.incomplete_samples + i.crc_errors +
                i.bad_dlc + i.rolling_counter_errors + i.unknown_frames,
            0u);
  ASSERT_TRUE(source.lastStatus());
  EXPECT_EQ(source.lastStatus()->sample_counter, 5999u);
  EXPECT_DOUBLE_EQ(source.lastStatus()->temperature_c, 41.25);
  EXPECT_EQ(source.read(s, 1.0), ReadStatus::kEndOfStream);
}

// A cheap deterministic sample source for the fault tests.
SimImu::SampleFn ramp() {
  auto k = std::make_shared<std::uint64_t>(0);
  return [k] {
    est::ImuSample s;
    s.seq = (*k)++;
    s.dt = 0.01;
    s.t = static_cast<double>(s.seq + 1) * 0.01;
    s.dtheta = Eigen::Vector3d(1e-6, -2e-6, 3e-6) * static_cast<double>(s.seq % 100);
    s.dv = Eigen::Vector3d(0.0, 0.0, -0.0980665);
    return s;
  };
}

struct FaultRun {
  std::vector<std::uint64_t> seqs;
  ImuIntegrity integrity;
};

FaultRun runWith(std::vector<Fault> faults, std::uint64_t samples = 300) {
  Link link;
  SimImuConfig cfg;
  cfg.max_samples = samples;
  cfg.faults = std::move(faults);
  SimImu imu(*link.imu_end, ramp(), cfg);
  CanImuSource source(*link.bench_end, decoderUnderTest(), 100.0);
  imu.start();
  FaultRun r;
  est::ImuSample s;
  ReadStatus st;
  while ((st = source.read(s, 10.0)) == ReadStatus::kSample) r.seqs.push_back(s.seq);
  EXPECT_EQ(st, ReadStatus::kEndOfStream);
  imu.join();
  r.integrity = source.integrity();
  return r;
}

bool strictlyIncreasing(const std::vector<std::uint64_t>& v) {
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i] <= v[i - 1]) return false;
  }
  return true;
}

TEST(SimImuFaults, DroppedFrameLeavesOneIncompleteSample) {
  const FaultRun r = runWith({{FaultKind::kDropFrame, 50, 2}});
  EXPECT_EQ(r.seqs.size(), 299u);
  EXPECT_EQ(r.integrity.incomplete_samples, 1u);
  EXPECT_EQ(r.integrity.rolling_counter_errors, 1u);
  EXPECT_TRUE(strictlyIncreasing(r.seqs));
}

TEST(SimImuFaults, CorruptCrcAndBadDlcAreCountedAndTheirSamplesLost) {
  const FaultRun r = runWith({{FaultKind::kCorruptCrc, 10, 0}, {FaultKind::kBadDlc, 20, 5}});
  EXPECT_EQ(r.integrity.crc_errors, 1u);
  EXPECT_EQ(r.integrity.bad_dlc, 1u);
  EXPECT_EQ(r.integrity.incomplete_samples, 2u);
  EXPECT_EQ(r.seqs.size(), 298u);
}

TEST(SimImuFaults, ReorderedSamplesAreRestoredToOrder) {
  const FaultRun r = runWith({{FaultKind::kReorder, 100}, {FaultKind::kReorder, 200}});
  EXPECT_EQ(r.seqs.size(), 300u);
  EXPECT_TRUE(strictlyIncreasing(r.seqs));
  EXPECT_EQ(r.integrity.out_of_order_samples, 2u);
  EXPECT_EQ(r.integrity.dropped_samples, 0u);
}

TEST(SimImuFaults, DuplicatedSampleIsDeliveredOnce) {
  const FaultRun r = runWith({{FaultKind::kDuplicate, 7}});
  EXPECT_EQ(r.seqs.size(), 300u);
  EXPECT_TRUE(strictlyIncreasing(r.seqs));
  EXPECT_EQ(r.integrity.duplicated_samples, 1u);
}

TEST(SimImuFaults, VirtualStallIsAGapOfDroppedSamples) {
  const FaultRun r = runWith({{FaultKind::kStallVirtual, 100, 0, 0.5}});
  EXPECT_EQ(r.integrity.dropped_samples, 50u);
  EXPECT_EQ(r.seqs.size(), 250u);
  EXPECT_EQ(r.integrity.rolling_counter_errors, 0u);  // a silent IMU uses no counters
}

TEST(SimImuFaults, BurstKeepsEveryValue) {
  const FaultRun r = runWith({{FaultKind::kBurst, 30, 0, 0.0, 20}});
  EXPECT_EQ(r.seqs.size(), 300u);
  EXPECT_TRUE(strictlyIncreasing(r.seqs));
  EXPECT_EQ(r.integrity.dropped_samples + r.integrity.out_of_order_samples, 0u);
}

TEST(SimImuFaults, WallStallMakesTheReaderTimeOutThenResume) {
  Link link;
  SimImuConfig cfg;
  cfg.max_samples = 20;
  cfg.faults = {{FaultKind::kStallWall, 10, 0, 0.5}};
  SimImu imu(*link.imu_end, ramp(), cfg);
  CanImuSource source(*link.bench_end, decoderUnderTest(), 100.0);
  imu.start();
  est::ImuSample s;
  for (int k = 0; k < 10; ++k) ASSERT_EQ(source.read(s, 5.0), ReadStatus::kSample);
  EXPECT_EQ(source.read(s, 0.02), ReadStatus::kTimeout);  // the IMU sleeps 0.5 s before sample 10
  ASSERT_EQ(source.read(s, 5.0), ReadStatus::kSample);
  EXPECT_EQ(s.seq, 10u);
  imu.join();
}

#ifndef NF_NATIVE_PROFILE  // the emulator alone: no decoder involved
TEST(SimImu, StopReturnsWhileTheConsumerIsNotReading) {
  Link link;
  SimImu imu(*link.imu_end, ramp(), SimImuConfig{});
  imu.start();
  CanImuSource source(*link.bench_end, decoderUnderTest(), 100.0);
  est::ImuSample s;
  ASSERT_EQ(source.read(s, 5.0), ReadStatus::kSample);
  // Let the emulator run ahead until the socket queue fills and its write blocks (it cannot get
  // further: nobody reads); stop() must wake and join it.
  const int fd = link.imu_end->fd();
  for (;;) {
    struct pollfd p {
      fd, POLLOUT, 0
    };
    if (::poll(&p, 1, 0) == 0) break;  // queue full
    std::this_thread::yield();
  }
  imu.stop();
  EXPECT_EQ(imu.error(), "");
  EXPECT_GT(imu.samplesProduced(), 1u);
}

TEST(SimImu, ConsumerGoingAwayEndsTheEmulatorWithAConnectionError) {
  Link link;
  SimImu imu(*link.imu_end, ramp(), SimImuConfig{});
  imu.start();
  link.bench_end.reset();
  imu.join();
  EXPECT_NE(imu.error().find("peer closed"), std::string::npos) << imu.error();
}

TEST(SimImu, RejectsAFaultOnAFrameThatDoesNotExist) {
  Link link;
  SimImuConfig cfg;
  cfg.faults = {{FaultKind::kDropFrame, 3, 6}};
  try {
    SimImu imu(*link.imu_end, ramp(), cfg);
    FAIL();
  } catch (const HalError& e) {
    EXPECT_STREQ(e.what(), "SimImu fault at sample 3: frame 6 is not 0-5");
  }
}

#endif

TEST(CanImuSourceReplay, ARecordedCandumpLogReplaysAsTheSameSamples) {
  const std::string path = testing::TempDir() + "replay" + std::to_string(::getpid()) + ".log";
  std::vector<est::ImuSample> sent;
  {
    CandumpSinkIo sink(path);
    SimImuConfig cfg;
    cfg.max_samples = 500;
    auto gen = ramp();
    SimImu imu(
        sink,
        [&] {
          est::ImuSample s = gen();
          sink.setFrameTime(1700000000.0 + s.t);
          sent.push_back(s);
          return s;
        },
        cfg);
    imu.run();
  }
  CanImuSource source(std::make_unique<CandumpReplayIo>(path), decoderUnderTest(), 100.0);
  EXPECT_EQ(source.identity(), "CAN IMU on candump log " + path);
  est::ImuSample s;
  std::size_t k = 0;
  while (source.read(s, 0.0) == ReadStatus::kSample) {
    ASSERT_LT(k, sent.size());
    EXPECT_EQ(s.seq, sent[k].seq);
    EXPECT_LE((s.dtheta - sent[k].dtheta).cwiseAbs().maxCoeff(), kDthetaLsb);
    ++k;
  }
  EXPECT_EQ(k, 500u);
  EXPECT_NEAR(source.integrity().max_gap_s, 0.01, 2e-6);  // logged times, microsecond resolution
  EXPECT_EQ(source.read(s, 0.0), ReadStatus::kEndOfStream);
  std::remove(path.c_str());
}

TEST(CanImuSourceSlcan, SimulatedImuBehindAnSlcanAdapterOverTcp) {
  TcpListener listener;
  std::unique_ptr<SlcanFrameIo> adapter;
  std::unique_ptr<SimImu> imu;
  std::thread serve([&] {
    const int fd = listener.accept(5.0);
    ASSERT_GE(fd, 0);
    SlcanOptions o;
    o.role = SlcanRole::kAdapter;
    adapter = std::make_unique<SlcanFrameIo>(fd, "adapter", o);
    SimImuConfig cfg;
    cfg.max_samples = 400;
    imu = std::make_unique<SimImu>(*adapter, ramp(), cfg);
    imu->run();
  });
  CanImuSource source(openSlcan("tcp://127.0.0.1:" + std::to_string(listener.port())), decoderUnderTest(), 100.0);
  est::ImuSample s;
  std::uint64_t n = 0;
  while (source.read(s, 10.0) == ReadStatus::kSample) {
    EXPECT_EQ(s.seq, n);
    ++n;
  }
  serve.join();
  EXPECT_EQ(n, 400u);
  EXPECT_EQ(source.integrity().frames, 400u * 6 + 4);
  EXPECT_EQ(source.integrity().crc_errors, 0u);
}

}  // namespace
}  // namespace nf::hal::can
