// CAN IMU codec: CRC, frame layout, resolution against the reference IMU's noise, quantisation
// without drift, and decoding of arbitrary 16-byte records (docs/can-imu-protocol.md).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "nf/estimation/parameters.h"
#include "nf/hal/can/codec.h"

#include <linux/can/error.h>

namespace nf::hal::can {
namespace {

constexpr double kDeg = 0.017453292519943295;

TEST(CanCrc, J1850CheckValueOverTheStandardString) {
  // The catalogue check value of CRC-8/SAE-J1850 (poly 0x1D, init/xorout 0xFF).
  const char* s = "123456789";
  EXPECT_EQ(crc8J1850(reinterpret_cast<const std::uint8_t*>(s), 9), 0x4B);
}

TEST(CanCrc, EverySingleBitFlipOfIdOrPayloadIsRejected) {
  const struct can_frame good = makeDataFrame(2, -123456789, 0xBEEF, 9);
  DecodedFrame d;
  ASSERT_EQ(decodeFrame(good, d), DecodeError::kNone);
  for (int bit = 0; bit < 64; ++bit) {
    struct can_frame f = good;
    f.data[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    EXPECT_EQ(decodeFrame(f, d), DecodeError::kBadCrc) << "payload bit " << bit;
  }
  for (int bit = 0; bit < 11; ++bit) {
    struct can_frame f = good;
    f.can_id ^= 1u << bit;
    const DecodeError e = decodeFrame(f, d);
    EXPECT_TRUE(e == DecodeError::kBadCrc || e == DecodeError::kUnknownId) << "ID bit " << bit;
  }
}

TEST(CanCodec, DataFrameBytesFollowTheDocumentedLayout) {
  // §3: value int32 LE, counter uint16 LE, rolling counter in the high nibble of byte 6, CRC last.
  const struct can_frame f = makeDataFrame(4, 0x11223344, 0xA55A, 0xC);
  EXPECT_EQ(f.can_id, kIdDvY);
  EXPECT_EQ(f.len, 8);
  const std::uint8_t expected[7] = {0x44, 0x33, 0x22, 0x11, 0x5A, 0xA5, 0xC0};
  EXPECT_EQ(std::memcmp(f.data, expected, 7), 0);
  const std::uint8_t crc_input[9] = {0x01, 0x05, 0x44, 0x33, 0x22, 0x11, 0x5A, 0xA5, 0xC0};
  EXPECT_EQ(f.data[7], crc8J1850(crc_input, 9));
}

TEST(CanCodec, StatusFrameRoundTripsNegativeTemperatureAndEightFlags) {
  ImuStatusReport s;
  s.temperature_c = -12.3125;  // an exact multiple of 0.0625
  s.bit_flags = 0xA5;
  s.sample_counter = 0xDEADBEEF;
  const struct can_frame f = makeStatusFrame(s, 7);
  EXPECT_EQ(f.can_id, kIdStatus);
  DecodedFrame d;
  ASSERT_EQ(decodeFrame(f, d), DecodeError::kNone);
  EXPECT_EQ(d.kind, FrameKind::kStatus);
  EXPECT_EQ(d.status.sample_counter, 0xDEADBEEFu);
  EXPECT_DOUBLE_EQ(d.status.temperature_c, -12.3125);
  EXPECT_EQ(d.status.bit_flags, 0xA5);
  EXPECT_EQ(d.rolling, 7);
  // The 12-bit field saturates instead of wrapping.
  s.temperature_c = 500.0;
  ASSERT_EQ(decodeFrame(makeStatusFrame(s, 0), d), DecodeError::kNone);
  EXPECT_DOUBLE_EQ(d.status.temperature_c, 2047 * kTemperatureLsbC);
}

TEST(CanCodec, ResolutionIsBelowOneThousandthOfTheReferencePerSampleNoiseAt100Hz) {
  const est::Parameters p = est::Parameters::reference();
  const double dt = 0.01;
  const double angle_noise = p.imu.gyro.arw * std::sqrt(dt);      // [rad] per sample
  const double velocity_noise = p.imu.accel.vrw * std::sqrt(dt);  // [m/s] per sample
  EXPECT_NEAR(angle_noise, 2.327e-7, 1e-10);
  EXPECT_LE(kDthetaLsb, 1e-3 * angle_noise);
  EXPECT_LE(kDvLsb, 1e-3 * velocity_noise);
  // Range: ±100 deg/s table rate with 10x margin, and 2 g with 10x margin, at 100 Hz.
  const double max_raw = 2147483647.0;
  EXPECT_GE(max_raw * kDthetaLsb, 10 * 100.0 * kDeg * dt);
  EXPECT_GE(max_raw * kDvLsb, 10 * 2 * 9.80665 * dt);
}

TEST(CanCodec, SampleRoundTripWithinHalfAnLsbAndNoQuantisationDrift) {
  SampleEncoder enc;
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d sum_true_a = Eigen::Vector3d::Zero(), sum_dec_a = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_true_v = Eigen::Vector3d::Zero(), sum_dec_v = Eigen::Vector3d::Zero();
  for (std::uint64_t k = 0; k < 20000; ++k) {
    est::ImuSample s;
    s.seq = k;
    for (int i = 0; i < 3; ++i) {
      s.dtheta[i] = 1e-3 * n(rng) + 3.3e-11;  // a sub-LSB constant that would vanish without carry
      s.dv[i] = 0.098 * n(rng) + 4.4e-10;
    }
    std::uint16_t sat = 0;
    const auto frames = enc.encode(s, &sat);
    ASSERT_EQ(sat, 0);
    for (unsigned i = 0; i < kFramesPerSample; ++i) {
      DecodedFrame d;
      ASSERT_EQ(decodeFrame(frames[i], d), DecodeError::kNone);
      ASSERT_EQ(d.index, i);
      ASSERT_EQ(d.counter16, static_cast<std::uint16_t>(k));
      ASSERT_EQ(d.rolling, k % 16);
      const double lsb = i < 3 ? kDthetaLsb : kDvLsb;
      const double truth = i < 3 ? s.dtheta[static_cast<int>(i)] : s.dv[static_cast<int>(i - 3)];
      // One sample may carry up to one LSB (its own half plus the carried half).
      ASSERT_LE(std::abs(d.raw * lsb - truth), lsb * (1.0 + 1e-6));
      if (i < 3) {
        sum_true_a[static_cast<int>(i)] += truth;
        sum_dec_a[static_cast<int>(i)] += d.raw * lsb;
      } else {
        sum_true_v[static_cast<int>(i - 3)] += truth;
        sum_dec_v[static_cast<int>(i - 3)] += d.raw * lsb;
      }
    }
  }
  for (int i = 0; i < 3; ++i) {
    // Summation round-off of the doubles (~1e-16 relative per add) bounds the tolerance too.
    EXPECT_LE(std::abs(sum_dec_a[i] - sum_true_a[i]), 0.5 * kDthetaLsb + 1e-12);
    EXPECT_LE(std::abs(sum_dec_v[i] - sum_true_v[i]), 0.5 * kDvLsb + 1e-11);
  }
}

TEST(CanCodec, OutOfRangeAndNanSaturateAndRaiseTheBitFlag) {
  SampleEncoder enc;
  est::ImuSample s;
  s.dtheta = Eigen::Vector3d(1.0, -1.0, std::nan(""));
  s.dv = Eigen::Vector3d(0.1, 0.0, 0.0);
  std::uint16_t sat = 0;
  const auto frames = enc.encode(s, &sat);
  EXPECT_EQ(sat, kBitGyroSaturated);
  DecodedFrame d;
  ASSERT_EQ(decodeFrame(frames[0], d), DecodeError::kNone);
  EXPECT_EQ(d.raw, 2147483647);
  ASSERT_EQ(decodeFrame(frames[1], d), DecodeError::kNone);
  EXPECT_EQ(d.raw, -2147483647 - 1);
  ASSERT_EQ(decodeFrame(frames[2], d), DecodeError::kNone);
  EXPECT_EQ(d.raw, 0);
}

TEST(CanCodec, RejectsEachKindOfForeignFrame) {
  DecodedFrame d;
  struct can_frame f = makeDataFrame(0, 1, 2, 3);
  f.len = 7;
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kBadDlc);
  f = makeDataFrame(0, 1, 2, 3);
  f.can_id |= CAN_EFF_FLAG;
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kUnknownId);
  f = makeDataFrame(0, 1, 2, 3);
  f.can_id |= CAN_RTR_FLAG;
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kUnknownId);
  f = makeDataFrame(0, 1, 2, 3);
  f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kErrorFrame);
  f = makeDataFrame(0, 1, 2, 3);
  f.can_id = kFilterId;  // reserved, never sent
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kUnknownId);
  f.len = 255;  // a DLC that would overrun data[] if trusted
  EXPECT_EQ(decodeFrame(f, d), DecodeError::kUnknownId);
}

// A million random 16-byte records: every one decodes or is rejected, and the assembler's
// counters account for each of them exactly once.
TEST(CanCodec, MillionRandomRecordsNeverCrashAndEveryFrameIsCounted) {
  std::mt19937_64 rng(20261213);
  SampleAssembler a(100.0);
  std::uint64_t ours = 0, foreign = 0, errors = 0, accepted = 0;
  const int n = 1000000;
  for (int k = 0; k < n; ++k) {
    unsigned char raw[sizeof(struct can_frame)];
    for (std::size_t i = 0; i < sizeof raw; i += 8) {
      const std::uint64_t r = rng();
      std::memcpy(raw + i, &r, 8);
    }
    struct can_frame f;
    std::memcpy(&f, raw, sizeof f);
    // Every 4th record gets one of our IDs and DLC 8, so the CRC path is exercised heavily too.
    if (k % 4 == 0) {
      f.can_id = kIdDthetaX + static_cast<std::uint32_t>(rng() % 7);
      f.len = 8;
    }
    DecodedFrame d;
    const DecodeError e = decodeFrame(f, d);
    if (e == DecodeError::kErrorFrame)
      ++errors;
    else if (e == DecodeError::kUnknownId)
      ++foreign;
    else
      ++ours;
    if (e == DecodeError::kNone) ++accepted;
    a.push(f, 0.01 * k);
  }
  const ImuIntegrity& i = a.integrity();
  EXPECT_EQ(i.frames + i.unknown_frames + i.error_frames, static_cast<std::uint64_t>(n));
  EXPECT_EQ(i.frames, ours);
  EXPECT_EQ(i.unknown_frames, foreign);
  EXPECT_EQ(i.error_frames, errors);
  EXPECT_EQ(i.frames - i.crc_errors - i.bad_dlc, accepted);
  // About 1/256 of the 250000 forced frames pass a random CRC (binomial, 5 sigma).
  EXPECT_NEAR(static_cast<double>(accepted), 250000.0 / 256.0, 5 * std::sqrt(250000.0 / 256.0));
}

}  // namespace
}  // namespace nf::hal::can
