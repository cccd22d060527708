// The IMU chunk codec: round trip within half an LSB (exact on the LSB grid), CRC-32 against zlib
// and the standard check value, refusals naming sample and field, and corruption found in the
// store naming trial and chunk.
#include <gtest/gtest.h>
#include <zlib.h>

#include <SQLiteCpp/SQLiteCpp.h>

#include <cmath>
#include <limits>
#include <random>

#include "nf/database/imu_recording.h"
#include "nf/database/store.h"
#include "nf/hal/can/protocol.h"
#include "store_test_util.h"

namespace nf::db {
namespace {

using testing::ScratchDir;

std::vector<nf::est::ImuSample> roundTrip(const std::vector<nf::est::ImuSample>& in, const RecordingFormat& f,
                                          std::size_t* bytes = nullptr) {
  const EncodedChunk c = encodeChunk(in.data(), in.size(), f);
  if (bytes) *bytes = c.data.size();
  std::vector<nf::est::ImuSample> out;
  decodeChunk(c.data, c.count, c.crc32, f, "test chunk", out);
  return out;
}

// Half an LSB, plus the rounding of q·lsb in double.
double bound(double lsb, double x) {
  return 0.5 * lsb + 4.0 * std::numeric_limits<double>::epsilon() * std::fabs(x);
}

TEST(ImuRecording, SimulatorDataRoundTripsWithinHalfAnLsb) {
  const auto in = testing::simulatedSamples(6000, 7);
  const RecordingFormat f;
  std::size_t bytes = 0;
  const auto out = roundTrip(in, f, &bytes);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_EQ(out[i].seq, in[i].seq) << i;
    ASSERT_NEAR(out[i].t, in[i].t, bound(f.time_lsb_s, in[i].t)) << i;
    ASSERT_NEAR(out[i].dt, in[i].dt, bound(f.time_lsb_s, in[i].dt)) << i;
    for (int k = 0; k < 3; ++k) {
      ASSERT_NEAR(out[i].dtheta[k], in[i].dtheta[k], bound(f.angle_lsb_rad, in[i].dtheta[k])) << i;
      ASSERT_NEAR(out[i].dv[k], in[i].dv[k], bound(f.dv_lsb_m_s, in[i].dv[k])) << i;
    }
    ASSERT_NEAR(out[i].table_angle, in[i].table_angle, bound(f.table_angle_lsb_rad, in[i].table_angle)) << i;
  }
  // Compactness (a size, not a speed): the reference IMU at 100 Hz on a turning table costs
  // ~20 bytes a sample against 88 in memory (docs/database.md gives the measured figure).
  const double per_sample = static_cast<double>(bytes) / static_cast<double>(in.size());
  std::printf("encoded: %.2f bytes/sample\n", per_sample);
  EXPECT_LT(per_sample, 24.0);
}

// The recording keeps what the CAN transport delivers without loss only if its LSBs are the
// protocol's (or finer).
static_assert(RecordingFormat{}.angle_lsb_rad == nf::hal::can::kDthetaLsb);
static_assert(RecordingFormat{}.dv_lsb_m_s == nf::hal::can::kDvLsb);

// Values k·LSB with int32 k: exactly what the CAN decoder produces (raw · kDthetaLsb).
TEST(ImuRecording, ValuesOnTheLsbGridAreExact) {
  const RecordingFormat f;
  std::mt19937_64 gen(99);
  std::uniform_int_distribution<std::int64_t> small(std::numeric_limits<std::int32_t>::min(),
                                                    std::numeric_limits<std::int32_t>::max());
  std::vector<nf::est::ImuSample> in(777);
  std::uint64_t seq = 1000;
  for (auto& s : in) {
    seq += 1 + gen() % 3;  // gaps
    s.seq = seq;
    s.t = static_cast<double>(small(gen)) * f.time_lsb_s;
    s.dt = static_cast<double>(small(gen)) * f.time_lsb_s;
    for (int k = 0; k < 3; ++k) {
      s.dtheta[k] = static_cast<double>(small(gen)) * f.angle_lsb_rad;
      s.dv[k] = static_cast<double>(small(gen)) * f.dv_lsb_m_s;
    }
    s.table_angle = static_cast<double>(small(gen)) * f.table_angle_lsb_rad;
  }
  std::swap(in[10].seq, in[11].seq);  // out of order
  in[20].seq = in[19].seq;            // duplicated
  const auto out = roundTrip(in, f);
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_EQ(out[i].seq, in[i].seq);
    ASSERT_EQ(out[i].t, in[i].t);
    ASSERT_EQ(out[i].dtheta, in[i].dtheta);
    ASSERT_EQ(out[i].dv, in[i].dv);
    ASSERT_EQ(out[i].table_angle, in[i].table_angle);
  }
}

TEST(ImuRecording, ExtremesOfTheQuantiserRoundTrip) {
  RecordingFormat f;
  std::vector<nf::est::ImuSample> in(3);
  const double big = std::ldexp(1.0, 59);  // LSBs
  in[0].table_angle = big * f.table_angle_lsb_rad;
  in[1].table_angle = -big * f.table_angle_lsb_rad;
  in[2].table_angle = big * f.table_angle_lsb_rad;
  in[2].seq = (std::uint64_t{1} << 59);
  const auto out = roundTrip(in, f);
  // Here a double's own spacing (~1e-7 rad) exceeds the LSB: the quantiser must not add to it.
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(out[i].table_angle, in[i].table_angle, bound(f.table_angle_lsb_rad, in[i].table_angle));
  }
  EXPECT_EQ(out[2].seq, in[2].seq);
}

TEST(ImuRecording, RefusesNonFiniteAndOutOfRangeNamingSampleAndField) {
  RecordingFormat f;
  std::vector<nf::est::ImuSample> in(5);
  for (std::size_t i = 0; i < in.size(); ++i) in[i].seq = i;
  in[3].dv.z() = std::numeric_limits<double>::infinity();
  try {
    encodeChunk(in.data(), in.size(), f);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kInvalidArgument);
    EXPECT_STREQ(e.what(), "recording sample 3 (seq 3): dv.z is not finite or beyond 2^60 LSB");
  }
  in[3].dv.z() = 0.0;
  in[1].t = 1e10;  // 1e19 ns: beyond the quantiser
  EXPECT_THROW(encodeChunk(in.data(), in.size(), f), StoreError);
  in[1].t = 0.0;
  f.chunk_samples = 0;
  EXPECT_THROW(encodeChunk(in.data(), in.size(), f), StoreError);
  f.chunk_samples = 6000;
  f.angle_lsb_rad = 0.0;
  try {
    encodeChunk(in.data(), in.size(), f);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_STREQ(e.what(), "recording format: angle_lsb_rad must be positive and finite");
  }
}

TEST(ImuRecording, Crc32MatchesZlibAndTheCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(check.data()), check.size()), 0xCBF43926u);
  const auto c = encodeChunk(testing::simulatedSamples(1000, 3).data(), 1000, RecordingFormat{});
  const auto z = ::crc32(0L, c.data.data(), static_cast<uInt>(c.data.size()));
  EXPECT_EQ(c.crc32, static_cast<std::uint32_t>(z));
}

TEST(ImuRecording, DecodeRefusesDamagedBlobs) {
  const RecordingFormat f;
  const auto in = testing::simulatedSamples(100, 4);
  const EncodedChunk c = encodeChunk(in.data(), in.size(), f);
  std::vector<nf::est::ImuSample> out;
  auto flipped = c.data;
  flipped[flipped.size() / 2] ^= 0x10;
  try {
    decodeChunk(flipped, c.count, c.crc32, f, "trial 4 recording chunk 2", out);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kCorrupt);
    EXPECT_NE(std::string(e.what()).find("trial 4 recording chunk 2: CRC-32 mismatch (stored 0x"), std::string::npos)
        << e.what();
  }
  // A truncated BLOB whose row CRC was recomputed (so only the structure check can catch it).
  auto cut = c.data;
  cut.resize(cut.size() - 3);
  try {
    decodeChunk(cut, c.count, crc32(cut.data(), cut.size()), f, "ctx", out);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("ctx: truncated BLOB"), std::string::npos) << e.what();
  }
  try {
    decodeChunk(c.data, c.count + 1, c.crc32, f, "ctx", out);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("BLOB holds 100 samples, its row says 101"), std::string::npos) << e.what();
  }
}

TEST(ImuRecording, StoreNamesTrialAndChunkOfACorruptBlob) {
  ScratchDir dir;
  const std::string path = dir.file("bench.db");
  Store s = Store::open(path);
  const RowId c = s.createCampaign(testing::sampleCampaign());
  const RowId t = s.insertPlannedTrials(c, testing::samplePlan(1))[0];
  s.markRunning(t, 1);
  auto rec = testing::sampleRecord(t, 1, 2000);  // 600 a chunk: chunks 0..3
  const auto original = rec.raw_samples;
  s.finishTrial(rec);
  const auto back = s.readRecording(t);
  ASSERT_EQ(back.size(), original.size());
  EXPECT_NEAR(back[1999].dtheta.z(), original[1999].dtheta.z(), 0.5e-10 + 1e-20);
  EXPECT_EQ(s.recordingInfo(t).chunks, 4u);
  {
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    SQLite::Statement get(raw, "SELECT data FROM imu_recordings WHERE trial_id = ? AND chunk_index = 2");
    get.bind(1, t);
    ASSERT_TRUE(get.executeStep());
    const auto* p = static_cast<const std::uint8_t*>(get.getColumn(0).getBlob());
    std::vector<std::uint8_t> data(p, p + get.getColumn(0).getBytes());
    get.reset();
    data[40] ^= 0x01;  // one bit
    SQLite::Statement put(raw, "UPDATE imu_recordings SET data = ? WHERE trial_id = ? AND chunk_index = 2");
    put.bind(1, data.data(), static_cast<int>(data.size()));
    put.bind(2, t);
    ASSERT_EQ(put.exec(), 1);
  }
  try {
    s.readRecording(t);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_EQ(e.kind(), StoreErrorKind::kCorrupt);
    EXPECT_NE(std::string(e.what()).find("trial " + std::to_string(t) + " recording chunk 2: CRC-32 mismatch"),
              std::string::npos)
        << e.what();
  }
  {
    SQLite::Database raw(path, SQLite::OPEN_READWRITE);
    raw.exec("DELETE FROM imu_recordings WHERE chunk_index = 1");
  }
  try {
    s.readRecording(t);
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("recording: chunk 1 is missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace nf::db
