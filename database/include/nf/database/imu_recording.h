#pragma once
// Compact lossless-at-LSB encoding of raw IMU samples into BLOB chunks (docs/database.md
// "BLOB layout"). Used by the Store; public so tests and benchmarks reach it directly.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "nf/database/records.h"
#include "nf/estimation/imu_sample.h"

namespace nf::db {

/// Encoding id stored in each chunk row and as the BLOB's first byte.
inline constexpr int kRecordingEncoding = 1;

struct EncodedChunk {
  std::uint64_t first_seq = 0;
  double t0_s = 0.0;
  std::size_t count = 0;
  std::uint32_t crc32 = 0;  ///< CRC-32 (IEEE 802.3) of `data`
  std::vector<std::uint8_t> data;
};

/// Encodes samples [begin, begin+count) with `format`'s LSBs. Throws StoreError InvalidArgument
/// naming sample and field for a non-finite value or one beyond the quantiser's range.
EncodedChunk encodeChunk(const nf::est::ImuSample* samples, std::size_t count, const RecordingFormat& format);

/// Decodes a chunk, appending to `out`. Throws StoreError Corrupt (message starts with
/// `context`, e.g. "trial 12 recording chunk 3") on CRC mismatch, truncation or trailing bytes.
void decodeChunk(const std::vector<std::uint8_t>& data, std::size_t count, std::uint32_t crc32,
                 const RecordingFormat& format, const std::string& context, std::vector<nf::est::ImuSample>& out);

/// CRC-32 (IEEE 802.3, reflected 0xEDB88320), as zlib's crc32().
std::uint32_t crc32(const std::uint8_t* data, std::size_t size);

}  // namespace nf::db
