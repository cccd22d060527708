// The profile decoder where the counter, the status and the values cannot simply be believed:
// non-finite values, a narrow counter reconciled with receive
// times, per-message counters, multiplexed status with packed flags, retransmissions without a
// counter, unknown frames summarised, and the profile refusals that go with them. The DBCs and
// profiles are written here; frames are built by hand from the DBC's layout where the point is
// what the decoder reads, and by ProfileEncoder where it is what the decoder counts.
#include <gtest/gtest.h>
#include <linux/can.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fuzz_profile_decoder.h"
#include "nf/hal/can/codec.h"
#include "nf/hal/can/imu_profile.h"
#include "nf/hal/can/profile_codec.h"

namespace nf::hal::can {
namespace {

namespace fs = std::filesystem;
const std::string kProfileDir = std::string(NF_SOURCE_DIR) + "/examples/imu-profiles/";

// A directory of its own per test, removed with everything in it.
class Files {
 public:
  Files()
      : dir_(fs::temp_directory_path() / ("nf_counter_" + std::to_string(::getpid()) + "_" + std::to_string(n_++))) {
    fs::create_directories(dir_);
  }
  ~Files() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  Files(const Files&) = delete;
  Files& operator=(const Files&) = delete;
  std::string write(const std::string& name, const std::string& text) const {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::string writeJson(const std::string& name, const nlohmann::json& doc) const { return write(name, doc.dump(2)); }

 private:
  static inline int n_ = 0;
  fs::path dir_;
};

nlohmann::json shipped(const std::string& name) {
  std::ifstream in(kProfileDir + name);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["dbc"] = kProfileDir + doc["dbc"].get<std::string>();
  return doc;
}

// The refusal's text after "PATH: ", checking that it is one line and names the file.
std::string refusal(const std::string& path) {
  try {
    (void)loadImuProfile(path);
  } catch (const ProfileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what.substr(std::min(what.size(), path.size() + 2));
  }
  ADD_FAILURE() << path << " was accepted";
  return "";
}

// The 1-based line of the first line of `text` that starts with `prefix`: the DBC reader's own
// numbering, found here independently of it.
int lineOf(const std::string& text, const std::string& prefix) {
  int line = 1;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find('\n', at);
    if (text.compare(at, prefix.size(), prefix) == 0) return line;
    if (end == std::string::npos) break;
    at = end + 1;
    ++line;
  }
  return -1;
}

std::vector<est::ImuSample> drain(ProfileDecoder& d) {
  std::vector<est::ImuSample> out;
  while (auto s = d.pop()) out.push_back(*s);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Item 15: values that are not finite.

TEST(ProfileNonFinite, ARangeThatOverflowsIsRefusedAtLoadWithTheDbcLine) {
  Files f;
  // 2^64 - 1 raw steps of 1e300 are beyond any double.
  const std::string dbc_text =
      "BO_ 256 RATE: 8 IMU\n"
      " SG_ RateX : 0|64@1+ (1E+300,0) [0|0] \"deg/s\" BENCH\n"
      "BO_ 257 REST: 8 IMU\n"
      " SG_ RateY : 0|16@1- (0.01,0) [0|0] \"deg/s\" BENCH\n"
      " SG_ RateZ : 16|16@1- (0.01,0) [0|0] \"deg/s\" BENCH\n"
      " SG_ AccX : 32|8@1- (0.1,0) [0|0] \"m/s2\" BENCH\n"
      " SG_ AccY : 40|8@1- (0.1,0) [0|0] \"m/s2\" BENCH\n"
      " SG_ AccZ : 48|8@1- (0.1,0) [0|0] \"m/s2\" BENCH\n"
      " SG_ Seq : 56|8@1+ (1,0) [0|0] \"\" BENCH\n";
  f.write("v.dbc", dbc_text);
  auto channel = [](const char* m, const char* s, const char* unit) {
    return nlohmann::json{{"message", m}, {"signal", s}, {"quantity", "rate"}, {"unit", unit}};
  };
  nlohmann::json doc = {{"dbc", "v.dbc"},
                        {"sample_rate_hz", 100},
                        {"closing_message", "REST"},
                        {"counter", {{"signal", "Seq"}}},
                        {"channels",
                         {{"gyro_x", channel("RATE", "RateX", "deg/s")},
                          {"gyro_y", channel("REST", "RateY", "deg/s")},
                          {"gyro_z", channel("REST", "RateZ", "deg/s")},
                          {"accel_x", channel("REST", "AccX", "m/s^2")},
                          {"accel_y", channel("REST", "AccY", "m/s^2")},
                          {"accel_z", channel("REST", "AccZ", "m/s^2")}}}};
  const std::string e = refusal(f.writeJson("p.json", doc));
  const std::string where = "v.dbc:" + std::to_string(lineOf(dbc_text, " SG_ RateX"));
  EXPECT_EQ(e.rfind("channels.gyro_x.signal: 'RateX' (" + where + ", factor ", 0), 0u) << e;
  EXPECT_NE(e.find("not finite"), std::string::npos) << e;

  // A finite DBC range that the profile's own scale makes overflow names the scale.
  doc["channels"]["gyro_x"] = channel("REST", "RateY", "deg/s");
  doc["channels"]["gyro_y"] = channel("REST", "RateY", "deg/s");
  doc["channels"]["gyro_y"]["scale"] = 1e12;
  EXPECT_NO_THROW(loadImuProfile(f.writeJson("ok.json", doc)));  // 327.67 * 1e12 deg/s is finite
  const std::string huge_dbc =
      "BO_ 256 RATE: 8 IMU\n"
      " SG_ RateX : 0|32@1- (1E+290,0) [0|0] \"deg/s\" BENCH\n" +
      dbc_text.substr(dbc_text.find("BO_ 257"));
  f.write("h.dbc", huge_dbc);
  doc["dbc"] = "h.dbc";
  doc["channels"]["gyro_x"] = channel("RATE", "RateX", "deg/s");
  doc["channels"]["gyro_x"]["scale"] = 1e12;  // 2^31 * 1e290 * 1e12 overflows; without the scale it does not
  const std::string s = refusal(f.writeJson("scale.json", doc));
  EXPECT_EQ(s, "channels.gyro_x.scale: 'RateX' (h.dbc:" + std::to_string(lineOf(huge_dbc, " SG_ RateX")) +
                   ", factor 1e+290, offset 0) times 1000000000000 deg/s ranges over [-inf, inf] in SI: not finite");
  doc["channels"]["gyro_x"].erase("scale");
  EXPECT_NO_THROW(loadImuProfile(f.writeJson("noscale.json", doc)));
}

// float32 NaN and infinity in the float profile's gyro frame: those samples are counted bad and
// not delivered, and their numbers are not counted as dropped.
TEST(ProfileNonFinite, ANanOrInfiniteSignalMakesABadSampleThatIsNotDelivered) {
  const ImuProfile p = loadImuProfile(kProfileDir + "float-imu.json");
  ProfileEncoder enc(p);
  ProfileDecoder dec(p);
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  const std::uint32_t nan_bits = 0x7FC00000u, inf_bits = 0x7F800000u;
  for (std::uint64_t k = 0; k < 40; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 1.0 / p.sample_rate_hz;
    s.dtheta.x() = 1e-4;
    const std::size_t n = enc.encode(s, {}, buf.data());
    // GyroRateY (bits 32-63 of IMU_GYRO, Intel): case y is body -x in this profile.
    if (k == 5) std::memcpy(buf[0].data + 4, &nan_bits, 4);
    if (k == 9) std::memcpy(buf[0].data + 8, &inf_bits, 4);
    for (std::size_t j = 0; j < n; ++j) dec.pushFd(buf[j], 0.005 * static_cast<double>(k));
  }
  dec.flush();
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), 38u);
  for (const auto& s : got) {
    EXPECT_TRUE(s.dtheta.allFinite() && s.dv.allFinite()) << s.seq;
    EXPECT_TRUE(s.seq != 5 && s.seq != 9) << s.seq;
  }
  const ImuIntegrity i = dec.integrity();
  EXPECT_EQ(i.bad_values, 2u);
  EXPECT_EQ(i.dropped_samples, 0u);
  EXPECT_EQ(i.incomplete_samples, 0u);
  EXPECT_EQ(i.samples, 38u);
}

// ---------------------------------------------------------------------------------------------
// Item 17: a narrow counter and the receive times.

// The J1939 profile with its counter cut to 8 bits: a period of 2.56 s at 100 Hz.
class NarrowCounter : public ::testing::Test {
 protected:
  void SetUp() override {
    nlohmann::json doc = shipped("j1939-imu.json");
    doc["counter"]["bits"] = 8;
    profile_ = loadImuProfile(files_.writeJson("j1939-8bit.json", doc));
    ASSERT_EQ(profile_.counter_bits, 8u);
  }
  // Samples 0..n-1 except [lost_from, lost_from + lost), received at `rx(k)`; returns what came out.
  std::vector<est::ImuSample> run(std::uint64_t n, std::uint64_t lost_from, std::uint64_t lost,
                                  const std::function<double(std::uint64_t)>& rx) {
    ProfileEncoder enc(profile_);
    decoder_ = std::make_unique<ProfileDecoder>(profile_);
    std::array<struct canfd_frame, kMaxProfileMessages> buf;
    for (std::uint64_t k = 0; k < n; ++k) {
      est::ImuSample s;
      s.seq = k;
      s.dt = 0.01;
      s.dtheta.z() = 1e-5 * static_cast<double>(k % 7);
      const std::size_t frames = enc.encode(s, {}, buf.data());
      if (k >= lost_from && k < lost_from + lost) continue;
      for (std::size_t j = 0; j < frames; ++j) decoder_->pushFd(buf[j], rx(k) + 2e-4 * static_cast<double>(j));
    }
    decoder_->flush();
    return drain(*decoder_);
  }
  // Receive times as a host stamps them: 100 Hz from an epoch, with up to 0.7 ms of jitter.
  static double hostTime(std::uint64_t k) {
    const double jitter = 7e-4 * std::sin(1.7 * static_cast<double>(k));
    return 1.7e9 + 0.01 * static_cast<double>(k) + jitter;
  }
  void expectNumbered(const std::vector<est::ImuSample>& got, std::uint64_t n, std::uint64_t lost_from,
                      std::uint64_t lost) {
    ASSERT_EQ(got.size(), n - lost);
    for (std::size_t i = 0; i < got.size(); ++i) {
      const std::uint64_t truth = i < lost_from ? i : i + lost;
      ASSERT_EQ(got[i].seq, truth) << i;
      // t = (seq + 1) / rate: early by 2.56 s per period the counter hid, were seq wrong.
      ASSERT_DOUBLE_EQ(got[i].t, static_cast<double>(truth + 1) / 100.0) << i;
    }
  }
  Files files_;
  ImuProfile profile_;
  std::unique_ptr<ProfileDecoder> decoder_;
};

TEST_F(NarrowCounter, LosingExactlyOnePeriodIsCountedFromTheReceiveTimes) {
  const auto got = run(1000, 400, 256, hostTime);
  expectNumbered(got, 1000, 400, 256);
  EXPECT_EQ(decoder_->integrity().dropped_samples, 256u);
  EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 0u);
}

TEST_F(NarrowCounter, LosingMoreThanHalfAPeriodIsCountedWhole) {
  for (const std::uint64_t lost : {std::uint64_t{150}, std::uint64_t{300}, std::uint64_t{1000}}) {
    const auto got = run(2000, 400, lost, hostTime);
    expectNumbered(got, 2000, 400, lost);
    EXPECT_EQ(decoder_->integrity().dropped_samples, lost) << lost;
    EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 0u) << lost;
    EXPECT_EQ(decoder_->integrity().out_of_order_samples, 0u) << lost;
  }
  // A sample two late is still two late, not one a period ahead: the time says it is behind.
  {
    ProfileEncoder enc(profile_);
    ProfileDecoder dec(profile_);
    std::vector<std::vector<struct canfd_frame>> by_sample;
    std::array<struct canfd_frame, kMaxProfileMessages> buf;
    for (std::uint64_t k = 0; k < 200; ++k) {
      est::ImuSample s;
      s.seq = k;
      s.dt = 0.01;
      const std::size_t n = enc.encode(s, {}, buf.data());
      by_sample.emplace_back(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(n));
    }
    std::vector<std::uint64_t> order;
    for (std::uint64_t k = 0; k < 200; ++k) {
      if (k == 100) continue;
      order.push_back(k);
      if (k == 102) order.push_back(100);  // two samples late, received now
    }
    double t = 1.7e9;
    for (const std::uint64_t k : order) {
      t += 0.01;
      for (const auto& f : by_sample[k]) dec.pushFd(f, t);
    }
    dec.flush();
    const auto got = drain(dec);
    ASSERT_EQ(got.size(), 200u);
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].seq, i);
    EXPECT_EQ(dec.integrity().out_of_order_samples, 1u);
    EXPECT_EQ(dec.integrity().dropped_samples, 0u);
  }
}

TEST_F(NarrowCounter, WithoutReceiveTimesAGapIsCountedByTheCounterAndSuspected) {
  // A log without times: 300 lost look like 44 to an 8-bit counter, and that is said.
  const auto got = run(1000, 400, 300, [](std::uint64_t) { return 0.0; });
  ASSERT_EQ(got.size(), 700u);
  EXPECT_EQ(decoder_->integrity().dropped_samples, 44u);
  EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 1u);
  // Exactly one period lost leaves nothing to see at all: the documented limit.
  (void)run(1000, 400, 256, [](std::uint64_t) { return 0.0; });
  EXPECT_EQ(decoder_->integrity().dropped_samples, 0u);
  EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 0u);
}

TEST_F(NarrowCounter, ReceiveTimesInBurstsStillResolveAPeriodTheirJitterLeavesApart) {
  // An adapter that hands over 16 samples at a time: every time stamp up to 0.16 s late, well
  // inside half the 2.56 s period.
  const auto bursty = [](std::uint64_t k) { return 1.7e9 + 0.16 * std::floor(static_cast<double>(k) / 16.0); };
  const auto got = run(2000, 1010, 300, bursty);
  expectNumbered(got, 2000, 1010, 300);
  EXPECT_EQ(decoder_->integrity().dropped_samples, 300u);
  EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 0u);
}

TEST_F(NarrowCounter, ReceiveTimesThatDoNotFollowTheSampleRateAreNotBelieved) {
  // Bursts of 200 samples every 2 s (the clock is off by up to most of a period), and a replay as
  // fast as it reads (10 us per sample): neither resolves a period, so the counter's 44 stands
  // and the gap is suspected.
  const std::vector<std::function<double(std::uint64_t)>> clocks = {
      [](std::uint64_t k) { return 1.7e9 + 2.0 * std::floor(static_cast<double>(k) / 200.0); },
      [](std::uint64_t k) { return 1e-5 * static_cast<double>(k); }};
  for (const auto& clock : clocks) {
    const auto got = run(2000, 1010, 300, clock);
    ASSERT_EQ(got.size(), 1700u);
    EXPECT_EQ(decoder_->integrity().dropped_samples, 44u);
    EXPECT_EQ(decoder_->integrity().counter_wrap_suspects, 1u);
  }
}

// ---------------------------------------------------------------------------------------------
// Items 18 and 19: a vendor layout with a counter of its own name in every message and a
// multiplexed status message (temperature on page 0, BIT flags packed in one signal on page 1,
// uptime on page 2).

const std::string kVendorDbc =
    "VERSION \"vendor IMU\"\n"
    "BU_: IMU BENCH\n"
    "BO_ 256 RATE: 8 IMU\n"
    " SG_ RateX : 0|16@1- (0.01,0) [-327.68|327.67] \"deg/s\" BENCH\n"
    " SG_ RateY : 16|16@1- (0.01,0) [-327.68|327.67] \"deg/s\" BENCH\n"
    " SG_ RateZ : 32|16@1- (0.01,0) [-327.68|327.67] \"deg/s\" BENCH\n"
    " SG_ RateSeq : 48|8@1+ (1,0) [0|255] \"\" BENCH\n"
    "BO_ 257 ACC: 8 IMU\n"
    " SG_ AccX : 0|16@1- (0.001,0) [-32.768|32.767] \"m/s2\" BENCH\n"
    " SG_ AccY : 16|16@1- (0.001,0) [-32.768|32.767] \"m/s2\" BENCH\n"
    " SG_ AccZ : 32|16@1- (0.001,0) [-32.768|32.767] \"m/s2\" BENCH\n"
    " SG_ Seq2 : 48|8@1+ (1,0) [0|255] \"\" BENCH\n"
    "BO_ 258 CLOSE: 8 IMU\n"
    " SG_ Seq3 : 0|8@1+ (1,0) [0|255] \"\" BENCH\n"
    "BO_ 259 STATUS: 8 IMU\n"
    " SG_ Page M : 0|8@1+ (1,0) [0|2] \"\" BENCH\n"
    " SG_ Temperature m0 : 8|16@1- (0.01,0) [-327.68|327.67] \"degC\" BENCH\n"
    " SG_ BitFlags m1 : 8|16@1+ (1,0) [0|65535] \"\" BENCH\n"
    " SG_ Uptime m2 : 8|32@1+ (1,0) [0|4294967295] \"s\" BENCH\n";

nlohmann::json vendorProfile() {
  auto channel = [](const char* m, const char* s, const char* unit) {
    return nlohmann::json{{"message", m}, {"signal", s}, {"quantity", "rate"}, {"unit", unit}};
  };
  return {{"dbc", "vendor.dbc"},
          {"sample_rate_hz", 100},
          {"channels",
           {{"gyro_x", channel("RATE", "RateX", "deg/s")},
            {"gyro_y", channel("RATE", "RateY", "deg/s")},
            {"gyro_z", channel("RATE", "RateZ", "deg/s")},
            {"accel_x", channel("ACC", "AccX", "m/s2")},
            {"accel_y", channel("ACC", "AccY", "m/s2")},
            {"accel_z", channel("ACC", "AccZ", "m/s2")}}},
          {"closing_message", "CLOSE"},
          {"counter", {{"signal", "Seq3"}, {"signals", {{"RATE", "RateSeq"}, {"ACC", "Seq2"}}}}},
          {"status",
           {{"message", "STATUS"},
            {"temperature", "Temperature"},
            {"flags",
             {{"gyro_fault", {{"signal", "BitFlags"}, {"bit", 0}}},
              {"accel_fault", {{"signal", "BitFlags"}, {"mask", 6}}},
              {"startup", {{"signal", "BitFlags"}, {"bit", 15}}}}}}}};
}

// One sample's frames by hand from kVendorDbc: RateX = k deg/s, the counter k mod 256 in each.
std::array<struct can_frame, 3> vendorFrames(std::uint64_t k) {
  std::array<struct can_frame, 3> f{};
  for (std::size_t i = 0; i < 3; ++i) {
    f[i].can_id = 256 + static_cast<canid_t>(i);
    f[i].len = 8;
  }
  const auto rate = static_cast<std::int16_t>(100 * static_cast<int>(k));  // 0.01 deg/s per bit
  std::memcpy(f[0].data, &rate, 2);
  f[0].data[6] = static_cast<std::uint8_t>(k);
  const std::int16_t g = 9810;  // AccZ = 9.81 m/s^2
  std::memcpy(f[1].data + 4, &g, 2);
  f[1].data[6] = static_cast<std::uint8_t>(k);
  f[2].data[0] = static_cast<std::uint8_t>(k);
  return f;
}

TEST(VendorLayout, PerMessageCountersRefuseASampleMixedFromTwo) {
  Files files;
  files.write("vendor.dbc", kVendorDbc);
  const ImuProfile p = loadImuProfile(files.writeJson("vendor.json", vendorProfile()));
  ASSERT_EQ(p.messages.size(), 3u);
  EXPECT_EQ(p.messages[0].counter->name, "RateSeq");
  EXPECT_EQ(p.messages[1].counter->name, "Seq2");
  EXPECT_EQ(p.messages[2].counter->name, "Seq3");
  ProfileDecoder dec(p);
  for (std::uint64_t k = 0; k < 30; ++k) {
    const auto f = vendorFrames(k);
    for (std::size_t j = 0; j < 3; ++j) {
      // Three frames lost across the boundary of samples 10 and 11: ACC and CLOSE of 10, RATE of
      // 11. In frame order RATE(10), ACC(11), CLOSE(11) look like one sample.
      if ((k == 10 && j > 0) || (k == 11 && j == 0)) continue;
      dec.push(f[j], 0.0);
    }
  }
  dec.flush();
  const auto got = drain(dec);
  ASSERT_EQ(got.size(), 28u);
  const double deg = 0.017453292519943295;
  for (const auto& s : got) {
    EXPECT_TRUE(s.seq != 10 && s.seq != 11) << s.seq;
    // Each sample's gyro is its own: RateX = seq deg/s.
    EXPECT_NEAR(s.dtheta.x() / s.dt, static_cast<double>(s.seq) * deg, 1e-9) << s.seq;
  }
  const ImuIntegrity i = dec.integrity();
  EXPECT_EQ(i.mixed_samples, 1u);
  EXPECT_EQ(i.incomplete_samples, 2u);
  EXPECT_EQ(i.dropped_samples, 0u);
}

TEST(VendorLayout, MultiplexedStatusPagesAndPackedFlagsAreReadFromTheirOwnPages) {
  Files files;
  files.write("vendor.dbc", kVendorDbc);
  const ImuProfile p = loadImuProfile(files.writeJson("vendor.json", vendorProfile()));
  ProfileDecoder dec(p);
  auto page = [](std::uint8_t n, std::uint32_t value) {
    struct can_frame f {};
    f.can_id = 259;
    f.len = 8;
    f.data[0] = n;
    std::memcpy(f.data + 1, &value, 4);  // little-endian from bit 8
    return f;
  };
  dec.push(page(0, static_cast<std::uint16_t>(2550)), 0.0);  // 25.50 degC
  ASSERT_TRUE(dec.lastStatus());
  EXPECT_DOUBLE_EQ(dec.lastStatus()->temperature_c, 25.5);
  EXPECT_EQ(dec.lastStatus()->bit_flags, 0u);
  // Page 1: bits 0, 1 and 15 of BitFlags: gyro fault (bit 0), accel fault (mask 6), startup (bit 15).
  dec.push(page(1, 0x8003u), 0.0);
  EXPECT_DOUBLE_EQ(dec.lastStatus()->temperature_c, 25.5);  // not on this page: kept
  EXPECT_EQ(dec.lastStatus()->bit_flags, kBitGyroFault | kBitAccelFault | kBitStartup);
  // Page 2 is the uptime: nothing of the profile's on it. Its bytes must not be read as flags.
  dec.push(page(2, 0xFFFFFFFFu), 0.0);
  EXPECT_EQ(dec.lastStatus()->bit_flags, kBitGyroFault | kBitAccelFault | kBitStartup);
  EXPECT_DOUBLE_EQ(dec.lastStatus()->temperature_c, 25.5);
  dec.push(page(1, 0x0004u), 0.0);  // bit 2 only: inside the accel mask
  EXPECT_EQ(dec.lastStatus()->bit_flags, kBitAccelFault);
  dec.push(page(0, static_cast<std::uint16_t>(-1250)), 0.0);
  EXPECT_DOUBLE_EQ(dec.lastStatus()->temperature_c, -12.5);
  EXPECT_EQ(dec.integrity().frames, 5u);
  EXPECT_EQ(dec.integrity().unknown_frames, 0u);

  // The encoder sends the pages in turn, and what it sends decodes to what it was given.
  ProfileEncoder enc(p);
  ProfileDecoder round(p);
  ImuStatusReport st;
  st.temperature_c = 41.25;
  st.bit_flags = kBitAccelFault | kBitStartup;
  std::vector<std::uint8_t> pages;
  for (int i = 0; i < 4; ++i) {
    const auto f = enc.encodeStatus(st);
    ASSERT_TRUE(f);
    pages.push_back(f->data[0]);
    round.pushFd(*f, 0.0);
  }
  EXPECT_EQ(pages, (std::vector<std::uint8_t>{0, 1, 0, 1}));
  ASSERT_TRUE(round.lastStatus());
  EXPECT_DOUBLE_EQ(round.lastStatus()->temperature_c, 41.25);
  EXPECT_EQ(round.lastStatus()->bit_flags, kBitAccelFault | kBitStartup);
}

// The vendor's uptime page as the status counter: 32 bits on page 2 number the 8-bit counter's
// samples absolutely, and the other pages, whose bytes overlap it, number nothing.
TEST(VendorLayout, AMultiplexedStatusCounterNumbersTheSamplesFromItsOwnPage) {
  Files files;
  files.write("vendor.dbc", kVendorDbc);
  nlohmann::json doc = vendorProfile();
  doc["status"]["sample_counter"] = "Uptime";
  const ImuProfile p = loadImuProfile(files.writeJson("vendor.json", doc));
  ASSERT_EQ(p.counter_bits, 8u);
  ASSERT_EQ(p.status_counter_bits, 32u);
  ProfileDecoder dec(p);
  auto page = [](std::uint8_t n, std::uint32_t value) {
    struct can_frame f {};
    f.can_id = 259;
    f.len = 8;
    f.data[0] = n;
    std::memcpy(f.data + 1, &value, 4);
    return f;
  };
  constexpr std::uint64_t kJoin = 1000000;  // 3906 * 256 + 64: the 8-bit counter says 64
  std::vector<est::ImuSample> got;
  for (std::uint64_t k = kJoin; k < kJoin + 300; ++k) {
    for (const auto& f : vendorFrames(k)) dec.push(f, 0.0);
    // Pages 0 and 1 carry bytes that would read as a counter of 0xFFFF7FFF: not their page.
    if (k % 100 == 33) dec.push(page(0, 0xFFFF7FFFu), 0.0);
    if (k % 100 == 66) dec.push(page(1, 0xFFFF7FFFu), 0.0);
    if (k % 100 == 99) dec.push(page(2, static_cast<std::uint32_t>(k)), 0.0);
    while (auto s = dec.pop()) got.push_back(*s);
  }
  ASSERT_EQ(got.size(), 300u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    const std::uint64_t truth = kJoin + i;
    if (got[i].seq_provisional) {
      EXPECT_LT(truth, kJoin + 100) << i;
      EXPECT_EQ(got[i].seq, truth - 3906 * 256) << i;
    } else {
      EXPECT_EQ(got[i].seq, truth) << i;
      EXPECT_DOUBLE_EQ(got[i].t, static_cast<double>(truth + 1) / 100.0) << i;
    }
  }
  // Read before the first uptime page: samples kJoin .. kJoin + 98 (kJoin + 99 is read after it).
  EXPECT_EQ(dec.integrity().provisional_samples, 99u);
  EXPECT_EQ(dec.integrity().resyncs, 0u);
  ASSERT_TRUE(dec.lastStatus());
  EXPECT_EQ(dec.lastStatus()->sample_counter, kJoin + 299);
}

TEST(VendorLayout, RefusesWhatTheFormatCannotMean) {
  Files files;
  files.write("vendor.dbc", kVendorDbc);
  auto refused = [&files](const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json doc = vendorProfile();
    edit(doc);
    return refusal(files.writeJson("bad.json", doc));
  };
  const std::string status_line = std::to_string(lineOf(kVendorDbc, "BO_ 259"));
  EXPECT_EQ(refused([](nlohmann::json& d) { d["counter"]["signals"]["STATUS"] = "Page"; }),
            "counter.signals.STATUS: 'STATUS' is not one of the sample's messages (those of the channels and the "
            "closing one)");
  EXPECT_EQ(refused([](nlohmann::json& d) { d["counter"]["signals"]["CLOSE"] = "Seq3"; }),
            "counter.signals.CLOSE: the closing message's counter is counter.signal");
  EXPECT_EQ(refused([](nlohmann::json& d) { d["counter"]["signals"]["ACC"] = "AccX"; }),
            "counter.signals.ACC: 'AccX' must be an unsigned integer signal");
  EXPECT_EQ(refused([](nlohmann::json& d) { d["counter"]["signals"] = "RateSeq"; }),
            "counter.signals: must be an object of message: counter signal, got \"RateSeq\"");
  // The multiplexor is not a status value.
  EXPECT_EQ(refused([](nlohmann::json& d) { d["status"]["temperature"] = "Page"; }),
            "status.temperature: 'Page' (vendor.dbc:" + std::to_string(lineOf(kVendorDbc, " SG_ Page")) +
                ") is the multiplexor of message 'STATUS'");
  // A multiplexed message cannot be one of the sample's.
  EXPECT_EQ(refused([](nlohmann::json& d) { d["closing_message"] = "STATUS"; }),
            "closing_message: 'STATUS' is multiplexed (by 'Page', vendor.dbc:" +
                std::to_string(lineOf(kVendorDbc, " SG_ Page")) + "); only the status message may be");
  (void)status_line;
  EXPECT_EQ(refused([](nlohmann::json& d) { d["status"]["flags"]["gyro_fault"]["bit"] = 16; }),
            "status.flags.gyro_fault.bit: 16 is not a bit of the 16-bit signal 'BitFlags' (allowed: 0 to 15)");
  EXPECT_EQ(refused([](nlohmann::json& d) { d["status"]["flags"]["accel_fault"]["mask"] = 65536; }),
            "status.flags.accel_fault.mask: 65536 is not a non-zero mask of the 16-bit signal 'BitFlags' (allowed: 1 "
            "to 65535)");
  EXPECT_EQ(refused([](nlohmann::json& d) {
              d["status"]["flags"]["startup"] = {{"signal", "BitFlags"}};
            }),
            "status.flags.startup: needs one of bit and mask");
}

// ---------------------------------------------------------------------------------------------
// Item 20: counting, and the refusals of a profile that would mix samples.

TEST(ProfileCounting, ARetransmittedFrameWithoutACounterIsADuplicateNotAnIncompleteSample) {
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  ASSERT_FALSE(p.messages[0].counter);  // ARI carries no counter: only IMU_STATUS does
  ProfileEncoder enc(p);
  ProfileDecoder dec(p);
  std::array<struct canfd_frame, kMaxProfileMessages> buf;
  for (std::uint64_t k = 0; k < 50; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    const std::size_t n = enc.encode(s, {}, buf.data());
    const double t = 1.7e9 + 0.01 * static_cast<double>(k);
    for (std::size_t j = 0; j < n; ++j) {
      dec.pushFd(buf[j], t + 1e-4 * static_cast<double>(j));
      if (k == 20 && j == 0) dec.pushFd(buf[j], t + 5e-5);  // ARI again at once: a CAN retransmission
    }
  }
  dec.flush();
  EXPECT_EQ(drain(dec).size(), 50u);
  EXPECT_EQ(dec.integrity().incomplete_samples, 0u);
  EXPECT_EQ(dec.integrity().duplicated_samples, 1u);
  EXPECT_EQ(dec.integrity().samples, 50u);

  // A still IMU sends the same ARI bytes every sample; with sample 20's closing frame lost, the
  // next ARI (a sample period later) is sample 21's, not a retransmission of 20's.
  ProfileEncoder still(p);
  ProfileDecoder late(p);
  for (std::uint64_t k = 0; k < 50; ++k) {
    est::ImuSample s;
    s.seq = k;
    s.dt = 0.01;
    const std::size_t n = still.encode(s, {}, buf.data());
    for (std::size_t j = 0; j < n; ++j) {
      if (k == 20 && j == n - 1) continue;
      late.pushFd(buf[j], 1.7e9 + 0.01 * static_cast<double>(k) + 1e-4 * static_cast<double>(j));
    }
  }
  late.flush();
  EXPECT_EQ(drain(late).size(), 49u);
  EXPECT_EQ(late.integrity().incomplete_samples, 1u);
  EXPECT_EQ(late.integrity().duplicated_samples, 0u);
  EXPECT_EQ(late.integrity().dropped_samples, 0u);
}

TEST(ProfileCounting, UnknownFramesAreSummarisedByIdentifier) {
  // The native protocol's frames read through the J1939 profile: nothing decodes.
  const ImuProfile p = loadImuProfile(kProfileDir + "j1939-imu.json");
  ProfileDecoder dec(p);
  SampleEncoder native;
  for (std::uint64_t k = 0; k < 100; ++k) {
    est::ImuSample s;
    s.seq = k;
    for (const auto& f : native.encode(s)) dec.push(f, 0.0);
  }
  ImuStatusReport st;
  dec.push(native.encodeStatus(st), 0.0);
  struct can_frame remote {};
  remote.can_id = 0x0CF02A80u | CAN_EFF_FLAG | CAN_RTR_FLAG;  // a remote request for ARI's id
  dec.push(remote, 0.0);
  dec.flush();
  EXPECT_FALSE(dec.pop());
  const ImuIntegrity i = dec.integrity();
  EXPECT_EQ(i.unknown_frames, 602u);
  EXPECT_EQ(i.frames, 0u);
  EXPECT_EQ(unknownFramesSummary(i),
            "602 unknown frames: 0x101 (100), 0x102 (100), 0x103 (100), 0x104 (100), 0x105 (100), 0x106 (100), "
            "0x107 (1), 0x0CF02A80 (1)");
  // Past the slots kept, the rest is counted in one.
  ImuIntegrity many;
  for (canid_t id = 1; id <= 12; ++id) countUnknownFrame(many, id);
  countUnknownFrame(many, 3);
  EXPECT_EQ(unknownFramesSummary(many),
            "13 unknown frames: 0x003 (2), 0x001 (1), 0x002 (1), 0x004 (1), 0x005 (1), 0x006 (1), 0x007 (1), "
            "0x008 (1), 4 more of other identifiers");
  EXPECT_EQ(unknownFramesSummary(ImuIntegrity{}), "");
}

TEST(ProfileRefusals, AClosingMessageListedBeforeTheOthersIsRefused) {
  Files files;
  nlohmann::json doc = shipped("j1939-imu.json");
  doc["closing_message"] = "ARI";
  doc.erase("counter");
  doc["status"].erase("temperature");
  doc.erase("status");
  doc["timestamp"] = "receive";
  std::ifstream in(kProfileDir + "j1939-imu.dbc");
  const std::string dbc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(refusal(files.writeJson("first.json", doc)),
            "closing_message: 'ARI' (j1939-imu.dbc:" + std::to_string(lineOf(dbc, "BO_ 2364549760 ARI")) +
                ") comes before 'ACCS' (j1939-imu.dbc:" + std::to_string(lineOf(dbc, "BO_ 2364550528 ACCS")) +
                "), but the closing message is sent last: the DBC must list the sample's messages in the order they "
                "are sent");
}

TEST(ProfileRefusals, AMultiplexorSignalIsRefusedWhereverItIsNamed) {
  Files files;
  std::ifstream in(kProfileDir + "float-imu.dbc");
  const std::string dbc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string mux = "float-imu.dbc:" + std::to_string(lineOf(dbc, " SG_ InfoPage M"));
  nlohmann::json doc = shipped("float-imu.json");
  doc["channels"]["gyro_z"]["message"] = "IMU_INFO";
  doc["channels"]["gyro_z"]["signal"] = "InfoPage";
  EXPECT_EQ(refusal(files.writeJson("mux.json", doc)),
            "channels.gyro_z.message: 'IMU_INFO' is multiplexed (by 'InfoPage', " + mux +
                "); only the status message may be");
  doc = shipped("float-imu.json");
  doc["status"] = {{"message", "IMU_INFO"}, {"temperature", "InfoPage"}};
  EXPECT_EQ(refusal(files.writeJson("mux2.json", doc)),
            "status.temperature: 'InfoPage' (" + mux + ") is the multiplexor of message 'IMU_INFO'");
  // A multiplexed status signal is fine: it is read from its page.
  doc["status"] = {{"message", "IMU_INFO"}, {"flags", {{"startup", "FirmwarePatch"}}}};
  EXPECT_NO_THROW(loadImuProfile(files.writeJson("mux3.json", doc)));
}

TEST(ProfileRefusals, IntegerRangesAreWrittenAsIntegersAndTheAsciiAccelerationUnitIsListed) {
  Files files;
  nlohmann::json doc = shipped("j1939-imu.json");
  doc["sample_rate_hz"] = 0;
  EXPECT_EQ(refusal(files.writeJson("rate.json", doc)), "sample_rate_hz: 0 is outside [1, 10000]");
  doc = shipped("j1939-imu.json");
  doc["counter"]["bits"] = 17;
  EXPECT_EQ(refusal(files.writeJson("bits.json", doc)), "counter.bits: 17 is outside [1, 16]");
  doc = shipped("j1939-imu.json");
  doc["channels"]["gyro_x"]["scale"] = 2e12;
  EXPECT_EQ(refusal(files.writeJson("scale.json", doc)),
            "channels.gyro_x.scale: 2000000000000.0 is outside [-1000000000000, 1000000000000]");
  doc = shipped("j1939-imu.json");
  doc["channels"]["accel_x"]["unit"] = "m/s/s";
  EXPECT_EQ(
      refusal(files.writeJson("unit.json", doc)),
      "channels.accel_x.unit: 'm/s/s' is not a unit of an accelerometer rate (allowed: m/s^2, m/s², m/s2, g, mg)");
  // m/s2 is m/s^2.
  doc["channels"]["accel_x"]["unit"] = "m/s2";
  const ImuProfile ascii = loadImuProfile(files.writeJson("ascii.json", doc));
  const ImuProfile caret = loadImuProfile(kProfileDir + "j1939-imu.json");
  EXPECT_EQ(ascii.channels[3].to_si, caret.channels[3].to_si);
}

// ---------------------------------------------------------------------------------------------
// The corpus of fuzz_profile_decoder, replayed in every build through the fuzzer's own body.

TEST(ProfileDecoderFuzzCorpus, EveryFileIsAccountedFor) {
  std::size_t files = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(NF_PROFILE_CORPUS_DIR)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto wrong = fuzz::runProfileDecoder(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    EXPECT_FALSE(wrong) << entry.path() << ": " << wrong.value_or("");
    ++files;
  }
  EXPECT_GE(files, 5u);
}

}  // namespace
}  // namespace nf::hal::can
