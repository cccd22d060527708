#pragma once
// Rate-sample input for `nfbench allan`: one column of a text/CSV file, or raw little-endian
// float64. Refusals are one-line RateFileError messages naming the file and the line (text) or
// sample index (binary): "gyro.csv:17: column 2: not a number 'abc'".
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace nf::bench {

class RateFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TextColumnOptions {
  int column = 1;  ///< 1-based column; columns are separated by commas, semicolons, tabs or spaces
};

/// Text/CSV: blank lines and lines starting with '#' or '%' are skipped; the first remaining line
/// is a header and skipped when its selected field is not a number. Every other line must have the
/// column and a finite number in it.
std::vector<double> readTextColumn(const std::string& path, const TextColumnOptions& options = {});

/// The header field of the selected column (the first non-comment line when that field is not a
/// number), or "" when the file has no header.
std::string readTextColumnHeader(const std::string& path, int column);

/// Raw little-endian IEEE-754 float64, no header. The size must be a multiple of 8 bytes and every
/// value finite.
std::vector<double> readBinaryFloat64(const std::string& path);

/// Throws RateFileError("<path>: N samples; at least <min> are needed for <why>") when too short.
void requireSamples(const std::string& path, std::size_t have, std::size_t min, const std::string& why);

}  // namespace nf::bench
