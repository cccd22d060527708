#include "nf/database/imu_recording.h"

#include <array>
#include <cmath>
#include <string>

#include <fmt/format.h>

#include "nf/database/store.h"

namespace nf::db {
namespace {

// Quantised values are kept within ±2^60 so that the second-order predictor 2·q1 − q0 and the
// residual q − p stay far inside int64 (|r| ≤ 2^62): no overflow, hence no silent wrap.
constexpr double kMaxQuantum = 1152921504606846976.0;  // 2^60

constexpr int kChannels = 10;
constexpr std::size_t kMaxChunkSamples = 1000000;
// Prediction order per channel: 2 where the value grows linearly (seq, t, unwrapped table angle,
// so a steady stream costs one byte), 1 where consecutive values are close (increments, dt).
constexpr std::array<int, kChannels> kOrder = {2, 2, 1, 1, 1, 1, 1, 1, 1, 2};
constexpr std::array<const char*, kChannels> kChannelName = {"seq",      "t",    "dt",   "dtheta.x", "dtheta.y",
                                                             "dtheta.z", "dv.x", "dv.y", "dv.z",     "table_angle"};

double lsbOf(int channel, const RecordingFormat& f) {
  switch (channel) {
    case 0:
      return 1.0;
    case 1:
    case 2:
      return f.time_lsb_s;
    case 3:
    case 4:
    case 5:
      return f.angle_lsb_rad;
    case 6:
    case 7:
    case 8:
      return f.dv_lsb_m_s;
    default:
      return f.table_angle_lsb_rad;
  }
}

double valueOf(int channel, const nf::est::ImuSample& s) {
  switch (channel) {
    case 0:
      return static_cast<double>(s.seq);  // not used: seq is quantised exactly below
    case 1:
      return s.t;
    case 2:
      return s.dt;
    case 3:
    case 4:
    case 5:
      return s.dtheta[channel - 3];
    case 6:
    case 7:
    case 8:
      return s.dv[channel - 6];
    default:
      return s.table_angle;
  }
}

void setValue(int channel, nf::est::ImuSample& s, std::int64_t q, double lsb) {
  const double x = static_cast<double>(q) * lsb;
  switch (channel) {
    case 0:
      s.seq = static_cast<std::uint64_t>(q);
      break;
    case 1:
      s.t = x;
      break;
    case 2:
      s.dt = x;
      break;
    case 3:
    case 4:
    case 5:
      s.dtheta[channel - 3] = x;
      break;
    case 6:
    case 7:
    case 8:
      s.dv[channel - 6] = x;
      break;
    default:
      s.table_angle = x;
      break;
  }
}

// Unsigned arithmetic: identical to signed within the ±2^60 bound, and defined (wrapping) for a
// corrupt BLOB that happens to pass the CRC.
std::int64_t predict(int order, std::int64_t q1, std::int64_t q2) {
  const auto u1 = static_cast<std::uint64_t>(q1);
  return order == 2 ? static_cast<std::int64_t>(2 * u1 - static_cast<std::uint64_t>(q2)) : q1;
}

void putVarint(std::vector<std::uint8_t>& out, std::uint64_t v) {
  while (v >= 0x80) {
    out.push_back(static_cast<std::uint8_t>(v | 0x80));
    v >>= 7;
  }
  out.push_back(static_cast<std::uint8_t>(v));
}

std::uint64_t zigzag(std::int64_t r) {
  return (static_cast<std::uint64_t>(r) << 1) ^ static_cast<std::uint64_t>(r >> 63);
}

std::int64_t unzigzag(std::uint64_t z) {
  return static_cast<std::int64_t>(z >> 1) ^ -static_cast<std::int64_t>(z & 1);
}

void checkFormat(const RecordingFormat& f) {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw StoreError(StoreErrorKind::kInvalidArgument,
                       std::string("recording format: ") + name + " must be positive and finite");
    }
  };
  positive(f.sample_rate_hz, "sample_rate_hz");
  positive(f.angle_lsb_rad, "angle_lsb_rad");
  positive(f.dv_lsb_m_s, "dv_lsb_m_s");
  positive(f.table_angle_lsb_rad, "table_angle_lsb_rad");
  positive(f.time_lsb_s, "time_lsb_s");
  // At most 10 varints of <= 10 bytes a sample: this keeps a chunk far below SQLite's default
  // 1e9-byte BLOB limit (SQLITE_MAX_LENGTH) and the int size of sqlite3_bind_blob.
  if (f.chunk_samples == 0 || f.chunk_samples > kMaxChunkSamples) {
    throw StoreError(StoreErrorKind::kInvalidArgument, "recording format: chunk_samples must be in [1, " +
                                                           std::to_string(kMaxChunkSamples) + "], got " +
                                                           std::to_string(f.chunk_samples));
  }
}

class Reader {
 public:
  Reader(const std::vector<std::uint8_t>& data, const std::string& context) : data_(data), context_(context) {}

  std::uint64_t varint() {
    std::uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (pos_ >= data_.size()) fail("truncated BLOB");
      const std::uint8_t b = data_[pos_++];
      v |= static_cast<std::uint64_t>(b & 0x7F) << shift;
      if ((b & 0x80) == 0) return v;
    }
    fail("malformed varint");
  }
  std::uint8_t byte() {
    if (pos_ >= data_.size()) fail("truncated BLOB");
    return data_[pos_++];
  }
  bool atEnd() const { return pos_ == data_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw StoreError(StoreErrorKind::kCorrupt, context_ + ": " + what + " at byte " + std::to_string(pos_));
  }

 private:
  const std::vector<std::uint8_t>& data_;
  const std::string& context_;
  std::size_t pos_ = 0;
};

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ data[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

EncodedChunk encodeChunk(const nf::est::ImuSample* samples, std::size_t count, const RecordingFormat& format) {
  checkFormat(format);
  EncodedChunk chunk;
  chunk.count = count;
  if (count > 0) {
    chunk.first_seq = samples[0].seq;
    chunk.t0_s = samples[0].t;
  }
  std::vector<std::uint8_t>& out = chunk.data;
  out.reserve(count * 20 + 16);
  out.push_back(static_cast<std::uint8_t>(kRecordingEncoding));
  putVarint(out, count);
  std::vector<std::int64_t> q(count);
  for (int c = 0; c < kChannels; ++c) {
    if (c == 0) {
      for (std::size_t i = 0; i < count; ++i) {
        if (static_cast<double>(samples[i].seq) >= kMaxQuantum) {
          throw StoreError(StoreErrorKind::kInvalidArgument,
                           "recording sample " + std::to_string(i) + ": seq beyond 2^60");
        }
        q[i] = static_cast<std::int64_t>(samples[i].seq);
      }
    } else {
      const double inv = 1.0 / lsbOf(c, format);
      for (std::size_t i = 0; i < count; ++i) {
        const double scaled = valueOf(c, samples[i]) * inv;
        if (!(std::fabs(scaled) < kMaxQuantum)) {  // also rejects NaN
          throw StoreError(StoreErrorKind::kInvalidArgument,
                           "recording sample " + std::to_string(i) + " (seq " + std::to_string(samples[i].seq) +
                               "): " + kChannelName[c] + " is not finite or beyond 2^60 LSB");
        }
        q[i] = std::llround(scaled);
      }
    }
    std::int64_t q1 = 0;
    std::int64_t q2 = 0;
    for (std::size_t i = 0; i < count; ++i) {
      // The first samples use zero history, so order 2 degrades gracefully to 1 then 0.
      const std::int64_t p = i == 0 ? 0 : (i == 1 ? q1 : predict(kOrder[c], q1, q2));
      putVarint(out, zigzag(q[i] - p));
      q2 = q1;
      q1 = q[i];
    }
  }
  chunk.crc32 = crc32(out.data(), out.size());
  return chunk;
}

void decodeChunk(const std::vector<std::uint8_t>& data, std::size_t count, std::uint32_t crc,
                 const RecordingFormat& format, const std::string& context, std::vector<nf::est::ImuSample>& out) {
  const std::uint32_t actual = crc32(data.data(), data.size());
  if (actual != crc) {
    throw StoreError(StoreErrorKind::kCorrupt,
                     context + fmt::format(": CRC-32 mismatch (stored 0x{:08X}, computed 0x{:08X})", crc, actual));
  }
  checkFormat(format);
  Reader in(data, context);
  const int encoding = in.byte();
  if (encoding != kRecordingEncoding) {
    in.fail("unknown encoding " + std::to_string(encoding) + " (this build reads " +
            std::to_string(kRecordingEncoding) + ")");
  }
  const std::uint64_t stored_count = in.varint();
  if (stored_count != count) {
    in.fail("BLOB holds " + std::to_string(stored_count) + " samples, its row says " + std::to_string(count));
  }
  const std::size_t base = out.size();
  out.resize(base + count);
  nf::est::ImuSample* s = out.data() + base;
  for (int c = 0; c < kChannels; ++c) {
    const double lsb = lsbOf(c, format);
    std::int64_t q1 = 0;
    std::int64_t q2 = 0;
    for (std::size_t i = 0; i < count; ++i) {
      const std::int64_t p = i == 0 ? 0 : (i == 1 ? q1 : predict(kOrder[c], q1, q2));
      const auto q =
          static_cast<std::int64_t>(static_cast<std::uint64_t>(p) + static_cast<std::uint64_t>(unzigzag(in.varint())));
      setValue(c, s[i], q, lsb);
      q2 = q1;
      q1 = q;
    }
  }
  if (!in.atEnd()) in.fail("trailing bytes after " + std::to_string(count) + " samples");
}

}  // namespace nf::db
