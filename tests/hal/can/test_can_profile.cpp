// IMU profiles: the native profile against the native codec (bit for bit), every shipped profile
// against the simulated world's truth within each signal's quantum, counter wrap, lost frames,
// the simulated IMU speaking a profile over a socketpair, and each class of bad profile.
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "nf/hal/can/can_imu_source.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"
#include "nf/hal/can/sim_imu.h"
#include "nf/hal/hal_error.h"
#include "nf/hal/sim/sim_world.h"

namespace nf::hal::can {
namespace {

const std::string kSourceDir = NF_SOURCE_DIR;
const std::string kProfileDir = kSourceDir + "/examples/imu-profiles/";
constexpr double kDeg = 0.017453292519943295;

sim::SimWorldConfig rotatingWorld(double rate_hz) {
  sim::SimWorldConfig c = sim::SimWorldConfig::reference(7);
  c.sample_rate = rate_hz;
  c.table_heading = 23.0 * kDeg;
  return c;
}

void spinUp(sim::SimWorld& w) {
  w.withTable([](sim::TableModel& t) { return t.commandRate(15.0 * kDeg); });
}

// The quantum of a channel in SI increments: an integer signal's factor, a float32's unit in the
// last place at the value's magnitude (twice: the carried residual adds up to one more).
double quantum(const ImuProfile& p, std::size_t channel, double value_si, double dt) {
  const ProfileChannel& ch = p.channels[channel];
  const double per = ch.quantity == ProfileQuantity::kRate ? dt : 1.0;
  if (ch.signal->value_type == dbc::ValueType::kInteger) return std::abs(ch.signal->factor * ch.to_si) * per;
  const double physical = std::abs(value_si / per / ch.to_si);
  return 2.0 * std::ldexp(std::max(physical, 1e-30), -23) * std::abs(ch.to_si) * per;
}

std::vector<struct canfd_frame> encodeWorld(const ImuProfile& p, sim::SimWorld& world, std::size_t samples,
                                            std::vector<est::ImuSample>* truth) {
  ProfileEncoder enc(p);
  std::vector<struct canfd_frame> frames;
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  ImuStatusReport status;
  status.temperature_c = 31.0;
  for (std::size_t i = 0; i < samples; ++i) {
    const est::ImuSample s = world.nextSample();
    if (truth) truth->push_back(s);
    const std::size_t n = enc.encode(s, status, buf.data());
    frames.insert(frames.end(), buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  return frames;
}

std::vector<est::ImuSample> drain(ProfileDecoder& d) {
  std::vector<est::ImuSample> out;
  while (auto s = d.pop()) out.push_back(*s);
  return out;
}

class ShippedProfile : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedProfile, DecodesTheSimulatedImuWithinEachSignalsQuantum) {
  const ImuProfile p = loadImuProfile(kProfileDir + GetParam());
  sim::SimWorld world(rotatingWorld(p.sample_rate_hz));
  spinUp(world);
  std::vector<est::ImuSample> truth;
  const std::size_t n = 3000;
  const auto frames = encodeWorld(p, world, n, &truth);
  ProfileDecoder dec(p);
  for (const auto& f : frames) dec.pushFd(f, 0.0);
  dec.flush();
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), n);
  const double dt = 1.0 / p.sample_rate_hz;
  std::array<double, 6> sum_err{}, max_quantum{};
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_EQ(got[k].seq, truth[k].seq);
    ASSERT_DOUBLE_EQ(got[k].t, truth[k].t);
    for (int i = 0; i < 3; ++i) {
      // Body axis i comes from case channel axis_index[i]: that channel's quantum bounds it.
      const std::size_t g = p.axis_index[static_cast<std::size_t>(i)];
      // A float's residual is at most half a unit in the last place of the value it came from:
      // this sample's or the one before.
      const std::size_t before = k > 0 ? k - 1 : 0;
      const double qa = quantum(p, g, std::max(std::abs(truth[k].dtheta[i]), std::abs(truth[before].dtheta[i])), dt);
      const double qv = quantum(p, g + 3, std::max(std::abs(truth[k].dv[i]), std::abs(truth[before].dv[i])), dt);
      ASSERT_LE(std::abs(got[k].dtheta[i] - truth[k].dtheta[i]), qa * (1 + 1e-9) + 1e-15) << GetParam() << " " << k;
      ASSERT_LE(std::abs(got[k].dv[i] - truth[k].dv[i]), qv * (1 + 1e-9) + 1e-15) << GetParam() << " " << k;
      sum_err[static_cast<std::size_t>(i)] += got[k].dtheta[i] - truth[k].dtheta[i];
      sum_err[static_cast<std::size_t>(i) + 3] += got[k].dv[i] - truth[k].dv[i];
      max_quantum[static_cast<std::size_t>(i)] = std::max(max_quantum[static_cast<std::size_t>(i)], qa);
      max_quantum[static_cast<std::size_t>(i) + 3] = std::max(max_quantum[static_cast<std::size_t>(i) + 3], qv);
    }
  }
  // The carried residual keeps the integral: no drift however coarse the quantum.
  for (std::size_t c = 0; c < 6; ++c) EXPECT_LE(std::abs(sum_err[c]), max_quantum[c] + 1e-12) << GetParam() << " " << c;
  const ImuIntegrity i = dec.integrity();
  EXPECT_EQ(i.samples, n);
  EXPECT_EQ(i.frames, frames.size());
  EXPECT_EQ(i.dropped_samples + i.incomplete_samples + i.duplicated_samples + i.out_of_order_samples + i.crc_errors +
                i.bad_dlc + i.rolling_counter_errors + i.unknown_frames,
            0u);
}

INSTANTIATE_TEST_SUITE_P(Profiles, ShippedProfile,
                         ::testing::Values("nfbench-native.json", "j1939-imu.json", "float-imu.json"));

struct can_frame classic(const struct canfd_frame& f) {
  return ProfileEncoder::toClassic(f);
}

TEST(NativeProfile, DecodesTheNativeStreamToBitIdenticalSamplesAndCounters) {
  const ImuProfile p = loadImuProfile(kProfileDir + "nfbench-native.json");
  sim::SimWorld world(rotatingWorld(100.0));
  spinUp(world);
  SampleEncoder enc;
  SampleAssembler native(100.0);
  ProfileDecoder profiled(p);
  std::vector<struct can_frame> frames;
  std::array<struct can_frame, kFramesPerSample> held{};
  for (std::uint64_t k = 0; k < 2500; ++k) {
    const est::ImuSample s = world.nextSample();
    auto f = enc.encode(s);
    if (k == 1500) {  // sent after sample 1501
      held = f;
      continue;
    }
    if (k == 1502) frames.insert(frames.end(), held.begin(), held.end());
    if (k == 300) f[2].data[kCrcByte] ^= 0x5A;  // corrupt: counted, sample incomplete
    for (unsigned j = 0; j < kFramesPerSample; ++j) {
      if (k == 700 && j == 4) continue;  // one frame lost
      if (k == 900) continue;            // a whole sample lost
      frames.push_back(f[j]);
    }
    if (k == 1200) frames.insert(frames.end(), f.begin(), f.end());  // sent twice
    if ((k + 1) % 100 == 0) {
      ImuStatusReport st;
      st.temperature_c = 40.5;
      st.bit_flags = kBitStartup | kBitGyroSaturated;
      st.sample_counter = static_cast<std::uint32_t>(k);
      frames.push_back(enc.encodeStatus(st));
    }
  }
  for (const auto& f : frames) {
    native.push(f, 0.0);
    profiled.push(f, 0.0);
  }
  native.flush();
  profiled.flush();
  std::size_t n = 0;
  while (auto a = native.pop()) {
    const auto b = profiled.pop();
    ASSERT_TRUE(b);
    ASSERT_EQ(a->seq, b->seq);
    ASSERT_EQ(a->t, b->t);
    ASSERT_EQ(a->dt, b->dt);
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(a->dtheta[i], b->dtheta[i]) << n;
      ASSERT_EQ(a->dv[i], b->dv[i]) << n;
    }
    ++n;
  }
  EXPECT_FALSE(profiled.pop());
  EXPECT_EQ(n, 2500u - 3);
  const ImuIntegrity a = native.integrity(), b = profiled.integrity();
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_EQ(a.samples, b.samples);
  EXPECT_EQ(a.crc_errors, b.crc_errors);
  EXPECT_EQ(a.incomplete_samples, b.incomplete_samples);
  EXPECT_EQ(a.dropped_samples, b.dropped_samples);
  EXPECT_EQ(a.duplicated_samples, b.duplicated_samples);
  EXPECT_EQ(a.out_of_order_samples, b.out_of_order_samples);
  EXPECT_EQ(a.rolling_counter_errors, b.rolling_counter_errors);
  EXPECT_EQ(b.out_of_order_samples, 1u);
  EXPECT_EQ(b.crc_errors, 1u);
  EXPECT_EQ(b.dropped_samples, 1u);
  ASSERT_TRUE(a.crc_errors == 1 && native.lastStatus() && profiled.lastStatus());
  EXPECT_EQ(native.lastStatus()->temperature_c, profiled.lastStatus()->temperature_c);
  EXPECT_EQ(native.lastStatus()->bit_flags, profiled.lastStatus()->bit_flags);
  EXPECT_EQ(native.lastStatus()->sample_counter, profiled.lastStatus()->sample_counter);
}

TEST(ProfileDecoder, UnwrapsTheSampleCounterAcrossItsWidth) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  ASSERT_EQ(p.counter_bits, 16u);
  ProfileEncoder enc(p);
  ProfileDecoder dec(p);
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  const std::uint64_t first = 65536 - 50;
  for (std::uint64_t k = 0; k < 200; ++k) {
    est::ImuSample s;
    s.seq = first + k;
    s.dt = 0.01;
    const std::size_t n = enc.encode(s, {}, buf.data());
    for (std::size_t j = 0; j < n; ++j) dec.push(classic(buf[j]), 0.0);
  }
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), 200u);
  for (std::size_t k = 0; k < got.size(); ++k) EXPECT_EQ(got[k].seq, first + k);
  EXPECT_EQ(dec.integrity().dropped_samples + dec.integrity().out_of_order_samples, 0u);
}

// The native profile with its sample counter cut to 8 bits (a period of 2.56 s at 100 Hz) and the
// status message's 32-bit counter: joining at sample 1e6, the numbers come from the status, and a
// bus-off of 1000 samples (nearly four periods) counts exactly 1000 dropped.
TEST(ProfileDecoder, NumbersAnEightBitCounterFromTheWiderStatusCounter) {
  std::ifstream in(kProfileDir + "nfbench-native.json");
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["dbc"] = kSourceDir + "/docs/nfbench-imu.dbc";
  doc["counter"]["bits"] = 8;
  const std::string path =
      (std::filesystem::temp_directory_path() / ("nf_profile_8bit_" + std::to_string(::getpid()) + ".json")).string();
  std::ofstream(path) << doc.dump(2);
  const ImuProfile p = loadImuProfile(path);
  std::remove(path.c_str());
  ASSERT_EQ(p.counter_bits, 8u);
  ASSERT_EQ(p.status_counter_bits, 32u);

  SampleEncoder imu;
  // Samples [first, last) with the status after every 100th (the native IMU's 1 Hz).
  auto stream = [&imu](std::uint64_t first, std::uint64_t last) {
    std::vector<struct can_frame> frames;
    for (std::uint64_t k = first; k < last; ++k) {
      est::ImuSample s;
      s.seq = k;
      for (const auto& f : imu.encode(s)) frames.push_back(f);
      if ((k + 1) % 100 == 0) {
        ImuStatusReport st;
        st.sample_counter = static_cast<std::uint32_t>(k);
        frames.push_back(imu.encodeStatus(st));
      }
    }
    return frames;
  };
  ProfileDecoder dec(p);
  std::vector<est::ImuSample> got;
  auto feed = [&](const std::vector<struct can_frame>& frames) {
    for (const auto& f : frames) {
      dec.push(f, 0.0);
      while (auto s = dec.pop()) got.push_back(*s);
    }
  };
  constexpr std::uint64_t kJoin = 1000000;  // 3906 * 256 + 64: the 8-bit counter says 64
  feed(stream(kJoin, kJoin + 300));
  ASSERT_EQ(got.size(), 300u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::uint64_t truth = kJoin + i;
    if (got[i].seq_provisional) {
      // Before the status after kJoin + 99: numbered from the 8-bit counter (64 for kJoin).
      EXPECT_LT(truth, kJoin + 100) << i;
      EXPECT_EQ(got[i].seq, truth - 3906 * 256) << i;
    } else {
      EXPECT_EQ(got[i].seq, truth) << i;
      EXPECT_DOUBLE_EQ(got[i].t, static_cast<double>(truth + 1) / 100.0) << i;
    }
  }
  EXPECT_EQ(dec.integrity().provisional_samples, 100u);

  struct can_frame bus_off {};
  bus_off.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  bus_off.len = CAN_ERR_DLC;
  dec.push(bus_off, 0.0);
  const std::uint64_t lost = 1000;
  (void)stream(kJoin + 300, kJoin + 300 + lost);  // sent while the controller was off the bus
  feed(stream(kJoin + 300 + lost, kJoin + 300 + lost + 200));
  dec.flush();
  while (auto s = dec.pop()) got.push_back(*s);
  ASSERT_EQ(got.size(), 500u);
  // Until the status after kJoin + 1399 the guess is the shortest outage: 1000 mod 256 = 232.
  EXPECT_TRUE(got[300].seq_provisional);
  EXPECT_EQ(got[300].seq, kJoin + 300 + 232);
  EXPECT_EQ(got.back().seq, kJoin + 300 + lost + 199);
  EXPECT_FALSE(got.back().seq_provisional);
  const ImuIntegrity i = dec.integrity();
  EXPECT_EQ(i.dropped_samples, lost);
  EXPECT_EQ(i.resyncs, 1u);
  EXPECT_EQ(i.error_frames, 1u);
  EXPECT_EQ(i.rolling_counter_errors, 0u);
  EXPECT_EQ(i.provisional_samples, 100u + 100u);
}

TEST(ProfileDecoder, CountsALostFrameAsIncompleteAndALostSampleAsDropped) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  ProfileDecoder clean(p);
  ProfileEncoder enc2(p);
  for (std::uint64_t k = 0; k < 100; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    const std::size_t n = enc2.encode(s, {}, buf.data());
    for (std::size_t j = 0; j < n; ++j) {
      if (k == 10 && j == 0) continue;
      if (k == 20 && j == n - 1) continue;
      if (k == 30) continue;
      clean.push(classic(buf[j]), 0.0);
    }
  }
  clean.flush();
  const auto got = drain(clean);
  EXPECT_EQ(got.size(), 97u);
  const ImuIntegrity i = clean.integrity();
  EXPECT_EQ(i.incomplete_samples, 2u);
  EXPECT_EQ(i.dropped_samples, 1u);
  EXPECT_EQ(i.samples, 97u);
  for (const auto& s : got) EXPECT_TRUE(s.seq != 10 && s.seq != 20 && s.seq != 30);
  for (std::size_t k = 1; k < got.size(); ++k) EXPECT_LT(got[k - 1].seq, got[k].seq);
}

TEST(ProfileDecoder, DeliversASampleThatArrivesLateWithinTheReorderDepthInOrder) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  ProfileEncoder enc(p);
  std::vector<std::vector<struct canfd_frame>> by_sample;
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  for (std::uint64_t k = 0; k < 40; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    s.dtheta.z() = 1e-4 * static_cast<double>(k);
    const std::size_t n = enc.encode(s, {}, buf.data());
    by_sample.emplace_back(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
  }
  // Sample 10 arrives after 12 (within the depth of 3), sample 25 after 30 (beyond it: too late).
  std::vector<std::uint64_t> order;
  for (std::uint64_t k = 0; k < 40; ++k) {
    if (k == 10 || k == 25) continue;
    order.push_back(k);
    if (k == 12) order.push_back(10);
    if (k == 30) order.push_back(25);
  }
  ProfileDecoder dec(p);
  for (const std::uint64_t k : order) {
    for (const auto& f : by_sample[k]) dec.pushFd(f, 0.0);
  }
  dec.flush();
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), 39u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::uint64_t k = i < 25 ? i : i + 1;
    EXPECT_EQ(got[i].seq, k);
    EXPECT_NEAR(got[i].dtheta.z(), 1e-4 * static_cast<double>(k), 0.0078125 * kDeg * 0.01);
  }
  EXPECT_EQ(dec.integrity().out_of_order_samples, 2u);  // 10 held and delivered, 25 too late
  EXPECT_EQ(dec.integrity().dropped_samples, 1u);       // 25, given up when 29 completed
}

TEST(ProfileDecoder, CountsForeignAndShortFrames) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  ProfileDecoder dec(p);
  struct can_frame foreign {};
  foreign.can_id = 0x123;
  foreign.len = 8;
  dec.push(foreign, 0.0);
  ProfileEncoder enc(p);
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  enc.encode(est::ImuSample{}, {}, buf.data());
  struct can_frame shortened = classic(buf[0]);
  shortened.len = 7;
  dec.push(shortened, 0.0);
  EXPECT_EQ(dec.integrity().unknown_frames, 1u);
  EXPECT_EQ(dec.integrity().bad_dlc, 1u);
  EXPECT_EQ(dec.integrity().frames, 1u);
}

TEST(SimImuWithProfile, SpeaksTheProfileOverASocketpair) {
  auto p = std::make_shared<const ImuProfile>(loadImuProfile(kProfileDir + "j1939-imu.json"));
  sim::SimWorld world(rotatingWorld(100.0));
  sim::SimWorld truth(rotatingWorld(100.0));
  spinUp(world);
  spinUp(truth);
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
  FdFrameIo imu_end(fds[0], "sim IMU end"), bench_end(fds[1], "bench end");
  SimImuConfig cfg;
  cfg.max_samples = 2000;
  cfg.profile = p;
  cfg.temperature_c = 45.0;
  cfg.faults.push_back({FaultKind::kDropFrame, 500, 1, 0.0, 0});
  SimImu imu(imu_end, SimImu::fromWorld(world), cfg);
  CanImuSource source(bench_end, std::make_unique<ProfileDecoder>(*p), p->sample_rate_hz);
  imu.start();
  est::ImuSample s;
  std::size_t n = 0;
  while (source.read(s, 10.0) == ReadStatus::kSample) {
    est::ImuSample t = truth.nextSample();
    if (t.seq == 500) t = truth.nextSample();  // lost with its ACCS frame
    ASSERT_EQ(s.seq, t.seq);
    for (int i = 0; i < 3; ++i) {
      ASSERT_LE(std::abs(s.dtheta[i] - t.dtheta[i]), 0.0078125 * kDeg * 0.01 * (1 + 1e-9));
      ASSERT_LE(std::abs(s.dv[i] - t.dv[i]), 0.01 * 0.01 * (1 + 1e-9));
    }
    ++n;
  }
  imu.join();
  EXPECT_EQ(imu.error(), "");
  EXPECT_EQ(n, 1999u);
  EXPECT_EQ(source.integrity().incomplete_samples, 1u);
  ASSERT_TRUE(source.lastStatus());
  EXPECT_DOUBLE_EQ(source.lastStatus()->temperature_c, 45.0);
  EXPECT_EQ(source.lastStatus()->sample_counter, 1999u % 65536u);
}

// The kernel's CAN_RAW_FILTER rule (net/can/af_can.c): a frame passes a filter when
// (frame id & mask) == (filter id & mask), the id carrying its EFF and RTR flags; any filter will do.
bool passes(const std::vector<struct can_filter>& filters, canid_t id) {
  return std::any_of(filters.begin(), filters.end(),
                     [id](const can_filter& f) { return (id & f.can_mask) == (f.can_id & f.can_mask); });
}

TEST(ProfileCanFilters, PassExactlyTheProfilesFramesAndNoForeignOrRemoteOnes) {
  for (const char* name : {"nfbench-native.json", "j1939-imu.json", "float-imu.json"}) {
    const ImuProfile p = loadImuProfile(kProfileDir + name);
    const auto filters = profileCanFilters(p);
    ProfileEncoder enc(p);
    std::array<struct canfd_frame, kMaxProfileMessages> buf;
    const std::size_t n = enc.encode(est::ImuSample{}, {}, buf.data());
    std::vector<canid_t> ours;
    for (std::size_t k = 0; k < n; ++k) ours.push_back(buf[k].can_id);
    if (const auto st = enc.encodeStatus({})) ours.push_back(st->can_id);
    EXPECT_EQ(filters.size(), ours.size()) << name;  // one per message, none twice
    for (const canid_t id : ours) {
      EXPECT_TRUE(passes(filters, id)) << name << " " << std::hex << id;
      EXPECT_FALSE(passes(filters, id | CAN_RTR_FLAG)) << name << " remote " << std::hex << id;
      const bool extended = (id & CAN_EFF_FLAG) != 0;
      // The other frame format with the same number, and the neighbouring ids.
      const canid_t bare = id & (extended ? CAN_EFF_MASK : CAN_SFF_MASK);
      const canid_t other = extended ? (bare & CAN_SFF_MASK) : (bare | CAN_EFF_FLAG);
      if (std::find(ours.begin(), ours.end(), other) == ours.end()) {
        EXPECT_FALSE(passes(filters, other)) << name;
      }
      for (const canid_t near : {id + 1, id - 1}) {
        if (std::find(ours.begin(), ours.end(), near) == ours.end()) {
          EXPECT_FALSE(passes(filters, near)) << name;
        }
      }
    }
    // Every standard id: only the profile's pass.
    for (canid_t id = 0; id <= CAN_SFF_MASK; ++id) {
      EXPECT_EQ(passes(filters, id), std::find(ours.begin(), ours.end(), id) != ours.end()) << name << " " << id;
    }
  }
}

// openSocketCan hands the profile's filters to setsockopt whole (no kernel CAN here: a socketpair
// stands in for the socket, and the CAN socket options are only recorded).
class FilterRecordingApi : public SocketApi {
 public:
  int fd = -1;
  std::vector<struct can_filter> filters;
  int socket(int, int, int) override { return fd; }
  int ioctl(int, unsigned long, void* arg) override {
    static_cast<struct ifreq*>(arg)->ifr_ifindex = 3;
    return 0;
  }
  int setsockopt(int f, int level, int name, const void* v, socklen_t len) override {
    if (level == SOL_CAN_RAW && name == CAN_RAW_FILTER) {
      const auto* first = static_cast<const struct can_filter*>(v);
      filters.assign(first, first + len / sizeof(struct can_filter));
    }
    if (level == SOL_CAN_RAW) return 0;
    return SocketApi::setsockopt(f, level, name, v, len);
  }
  int bind(int, const struct sockaddr*, socklen_t) override { return 0; }
};

TEST(ProfileCanFilters, OpenSocketCanSetsThemAndRefusesAnEmptyList) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
  FilterRecordingApi api;
  api.fd = fds[0];
  const auto want = profileCanFilters(p);
  auto io = openSocketCan("can0", api, want);
  ASSERT_EQ(api.filters.size(), 3u);
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(api.filters[i].can_id, want[i].can_id);
    EXPECT_EQ(api.filters[i].can_mask, want[i].can_mask);
  }
  EXPECT_EQ(api.filters[0].can_id, 0x0CF02A80u | CAN_EFF_FLAG);  // ARI, 29-bit
  EXPECT_EQ(api.filters[0].can_mask, CAN_EFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
  io.reset();
  ::close(fds[1]);
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
  api.fd = fds[0];
  try {
    openSocketCan("can0", api, {});
    ADD_FAILURE() << "an empty filter list was accepted";
  } catch (const HalError& e) {
    EXPECT_EQ(e.kind(), HalErrorKind::kConfig);
    EXPECT_STREQ(e.what(), "0 receive filters for CAN interface 'can0', allowed 1 to 512");
  }
  ::close(fds[1]);
}

TEST(FdFrameIoCanFd, CarriesFdAndClassicFramesOverAStreamAndASeqpacketPair) {
  for (const int type : {SOCK_STREAM, SOCK_SEQPACKET}) {
    int fds[2];
    ASSERT_EQ(socketpair(AF_UNIX, type, 0, fds), 0);
    FdFrameIo a(fds[0], "a"), b(fds[1], "b");
    a.enableCanFd();
    b.enableCanFd();
    std::vector<struct canfd_frame> sent(3);
    for (std::size_t i = 0; i < sent.size(); ++i) {
      std::memset(&sent[i], 0, sizeof sent[i]);
      sent[i].can_id = 0x200 + static_cast<canid_t>(i);
      sent[i].len = i == 1 ? 8 : 12 + 52 * static_cast<std::uint8_t>(i / 2);  // 12, 8, 64 bytes
      for (std::size_t k = 0; k < sent[i].len; ++k) sent[i].data[k] = static_cast<std::uint8_t>(7 * i + k);
    }
    a.writeFdFrames(sent.data(), sent.size());
    struct can_frame classic {};
    classic.can_id = 0x321;
    classic.len = 3;
    classic.data[2] = 0xAB;
    a.writeFrame(classic);
    for (const auto& want : sent) {
      struct canfd_frame got;
      double t = 0;
      ASSERT_EQ(b.readFdFrame(got, t, 1.0), IoStatus::kFrame);
      EXPECT_EQ(got.can_id, want.can_id);
      ASSERT_EQ(got.len, want.len);
      EXPECT_EQ(std::memcmp(got.data, want.data, want.len), 0);
    }
    // A classic reader of an FD link gets the classic frame and skips longer ones.
    a.writeFdFrames(sent.data(), 1);
    a.writeFrame(classic);
    struct can_frame got;
    double t = 0;
    ASSERT_EQ(b.readFrame(got, t, 1.0), IoStatus::kFrame);  // the 0x321 of the first batch
    EXPECT_EQ(got.can_id, 0x321u);
    ASSERT_EQ(b.readFrame(got, t, 1.0), IoStatus::kFrame);
    EXPECT_EQ(got.can_id, 0x321u);
    EXPECT_EQ(got.len, 3);
    EXPECT_EQ(got.data[2], 0xAB);
    EXPECT_EQ(b.badRecords(), 1u);
  }
}

TEST(FdFrameIoCanFd, AClassicTransportRefusesALongFrame) {
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  FdFrameIo a(fds[0], "classic a"), b(fds[1], "classic b");
  struct canfd_frame f {};
  f.can_id = 0x200;
  f.len = 12;
  EXPECT_THROW(a.writeFdFrames(&f, 1), HalError);
}

TEST(SimImuWithProfile, SpeaksTheFloatProfileInCanFdFrames) {
  auto p = std::make_shared<const ImuProfile>(loadImuProfile(kProfileDir + "float-imu.json"));
  ASSERT_TRUE(p->needsCanFd());
  sim::SimWorld world(rotatingWorld(p->sample_rate_hz));
  sim::SimWorld truth(rotatingWorld(p->sample_rate_hz));
  spinUp(world);
  spinUp(truth);
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_STREAM, 0, fds), 0);
  FdFrameIo imu_end(fds[0], "sim IMU end"), bench_end(fds[1], "bench end");
  imu_end.enableCanFd();
  bench_end.enableCanFd();
  SimImuConfig cfg;
  cfg.max_samples = 2000;
  cfg.sample_rate = p->sample_rate_hz;
  cfg.profile = p;
  cfg.samples_per_write = 16;
  SimImu imu(imu_end, SimImu::fromWorld(world), cfg);
  CanImuSource source(bench_end, std::make_unique<ProfileDecoder>(*p), p->sample_rate_hz);
  imu.start();
  est::ImuSample s;
  std::size_t n = 0;
  while (source.read(s, 10.0) == ReadStatus::kSample) {
    const est::ImuSample t = truth.nextSample();
    ASSERT_EQ(s.seq, t.seq);
    // float32: a few units in the last place of rates of at most ~1 rad/s and ~10 m/s^2.
    ASSERT_LE((s.dtheta - t.dtheta).cwiseAbs().maxCoeff(), 4.0 * std::ldexp(1.0, -23) * 0.005);
    ASSERT_LE((s.dv - t.dv).cwiseAbs().maxCoeff(), 4.0 * std::ldexp(16.0, -23) * 0.005);
    ++n;
  }
  imu.join();
  EXPECT_EQ(imu.error(), "");
  EXPECT_EQ(n, 2000u);
  const ImuIntegrity i = source.integrity();
  EXPECT_EQ(i.frames, 2000u * 3);
  EXPECT_EQ(i.dropped_samples + i.incomplete_samples + i.bad_dlc + i.unknown_frames, 0u);
}

// Bad profiles: each error class names the file and the JSON path.
class BadProfile : public ::testing::Test {
 protected:
  std::string write(const std::function<void(nlohmann::json&)>& edit) {
    std::ifstream in(kProfileDir + "j1939-imu.json");
    nlohmann::json doc = nlohmann::json::parse(in);
    doc["dbc"] = kProfileDir + "j1939-imu.dbc";
    edit(doc);
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("nf_profile_" + std::to_string(::getpid()) + "_" + std::to_string(count_++) + ".json"))
                                 .string();
    std::ofstream(path) << doc.dump(2);
    paths_.push_back(path);
    return path;
  }
  std::string error(const std::function<void(nlohmann::json&)>& edit) {
    const std::string path = write(edit);
    try {
      loadImuProfile(path);
    } catch (const ProfileError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
      return what.substr(path.size() + 2);
    }
    ADD_FAILURE() << "accepted";
    return "";
  }
  void TearDown() override {
    for (const auto& p : paths_) std::remove(p.c_str());
  }
  std::vector<std::string> paths_;
  int count_ = 0;
};

TEST_F(BadProfile, TheShippedOneReads) {
  EXPECT_NO_THROW(loadImuProfile(write([](nlohmann::json&) {})));
}

TEST_F(BadProfile, WithoutACounterSamplesAreNumberedAsTheyCompleteAndStampedOnReceipt) {
  const ImuProfile p = loadImuProfile(write([](nlohmann::json& d) {
    d.erase("counter");
    d["timestamp"] = "receive";
  }));
  ASSERT_FALSE(p.hasCounter());
  ProfileEncoder enc(p);
  ProfileDecoder dec(p);
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  const double rx0 = 1.7e9;
  for (std::uint64_t k = 0; k < 50; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    const std::size_t n = enc.encode(s, {}, buf.data());
    for (std::size_t j = 0; j < n; ++j) {
      if (k == 20 && j == n - 1) continue;  // the closing frame lost
      dec.pushFd(buf[j], rx0 + 0.01 * static_cast<double>(k) + 0.001 * static_cast<double>(j));
    }
  }
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), 49u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    // Sample 20 is given up when 21's first message repeats its slot: it keeps its number.
    const std::uint64_t k = i < 20 ? i : i + 1;
    EXPECT_EQ(got[i].seq, k);
    const double closing_rx = rx0 + 0.01 * static_cast<double>(k) + 0.001 * static_cast<double>(p.messages.size() - 1);
    const double first_rx = rx0 + 0.001 * static_cast<double>(p.messages.size() - 1);
    EXPECT_NEAR(got[i].t, closing_rx - first_rx + 0.01, 1e-6);
  }
  EXPECT_EQ(dec.integrity().incomplete_samples, 1u);
  EXPECT_EQ(dec.integrity().dropped_samples, 0u);
}

TEST_F(BadProfile, CounterTimestampWithoutACounter) {
  EXPECT_EQ(error([](nlohmann::json& d) {
              d.erase("counter");
              d["timestamp"] = "counter";
            }),
            "timestamp: 'counter' needs a counter signal (counter.signal)");
}

TEST_F(BadProfile, UnknownSignal) {
  EXPECT_EQ(error([](nlohmann::json& d) { d["channels"]["gyro_x"]["signal"] = "RateX"; }),
            "channels.gyro_x.signal: 'RateX' is not a signal of message 'ARI' in j1939-imu.dbc");
}

TEST_F(BadProfile, UnknownMessage) {
  EXPECT_EQ(error([](nlohmann::json& d) { d["channels"]["accel_z"]["message"] = "ACC"; }),
            "channels.accel_z.message: 'ACC' is not a message in j1939-imu.dbc");
}

TEST_F(BadProfile, UnknownUnit) {
  const std::string e = error([](nlohmann::json& d) { d["channels"]["gyro_y"]["unit"] = "rpm"; });
  EXPECT_EQ(e.rfind("channels.gyro_y.unit: 'rpm' is not a unit of a gyro rate", 0), 0u) << e;
  const std::string a = error([](nlohmann::json& d) { d["channels"]["accel_x"]["unit"] = "deg/s"; });
  EXPECT_EQ(a.rfind("channels.accel_x.unit: 'deg/s' is not a unit of an accelerometer", 0), 0u) << a;
}

TEST_F(BadProfile, CounterNotInTheClosingMessage) {
  const std::string e = error([](nlohmann::json& d) { d["counter"]["signal"] = "PitchRate"; });
  EXPECT_EQ(e, "counter.signal: 'PitchRate' is not a signal of the closing message 'IMU_STATUS' in j1939-imu.dbc");
}

TEST_F(BadProfile, StatusCounterNarrowerThanTheSampleCounter) {
  // SensorTemperature is an unsigned 8-bit signal of IMU_STATUS; the sample counter has 16 bits.
  EXPECT_EQ(error([](nlohmann::json& d) { d["status"]["sample_counter"] = "SensorTemperature"; }),
            "status.sample_counter: 'SensorTemperature' has 8 bits, fewer than counter.bits (16)");
  const ImuProfile p =
      loadImuProfile(write([](nlohmann::json& d) { d["status"]["sample_counter"] = "SampleCounter"; }));
  EXPECT_EQ(p.status_counter_bits, 16u);  // as wide as the sample counter: it numbers nothing more
}

TEST_F(BadProfile, BadAxisMap) {
  EXPECT_EQ(error([](nlohmann::json& d) {
              d["axes"] = {"x", "-x", "z"};
            }),
            "axes[1]: case axis 'x' is used twice: the map must be a permutation");
  EXPECT_EQ(error([](nlohmann::json& d) {
              d["axes"] = {"w", "y", "z"};
            }),
            "axes[0]: must be one of x, y, z, -x, -y, -z, got \"w\"");
  EXPECT_EQ(error([](nlohmann::json& d) { d["axes"] = {"x", "y"}; }).rfind("axes: must be a list of three", 0), 0u);
}

TEST_F(BadProfile, UnknownFieldAndQuantity) {
  EXPECT_EQ(error([](nlohmann::json& d) { d["channels"]["gyro_z"]["quantity"] = "angle"; }),
            "channels.gyro_z.quantity: 'angle' is not 'rate' or 'increment'");
  EXPECT_EQ(error([](nlohmann::json& d) { d["sample_rte_hz"] = 100; }).rfind("sample_rte_hz: unknown field", 0), 0u);
}

}  // namespace
}  // namespace nf::hal::can
