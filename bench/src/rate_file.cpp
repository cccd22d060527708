#include "nf/bench/rate_file.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>

#include "nf/input/input_file.h"

namespace nf::bench {
namespace {

bool isSeparator(char c) {
  return c == ',' || c == ';' || c == '\t' || c == ' ';
}

// The 1-based field `column` of `line`; empty fields between commas count, runs of blanks do not.
bool field(const std::string& line, int column, std::string& out) {
  int index = 0;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i <= n) {
    while (i < n && (line[i] == ' ' || line[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < n && !isSeparator(line[j])) ++j;
    if (++index == column) {
      out = line.substr(i, j - i);
      return true;
    }
    while (j < n && (line[j] == ' ' || line[j] == '\t')) ++j;
    if (j < n && (line[j] == ',' || line[j] == ';')) ++j;
    if (j >= n) break;
    i = j;
  }
  return false;
}

bool parseNumber(const std::string& text, double& value) {
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (begin != end && *begin == '+') ++begin;
  const auto result = std::from_chars(begin, end, value);
  return result.ec == std::errc() && result.ptr == end;
}

std::ifstream open(const std::string& path) {
  try {
    return input::openInputFile(path, "rate file", input::kMaxDataFileBytes);
  } catch (const input::InputError& e) {
    throw RateFileError(e.what());
  }
}

}  // namespace

std::vector<double> readTextColumn(const std::string& path, const TextColumnOptions& options) {
  if (options.column < 1) throw RateFileError(path + ": --column must be >= 1");
  std::ifstream in = open(path);
  std::vector<double> values;
  std::string line, text;
  long line_no = 0;
  bool first_data_line = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#' || line[start] == '%') continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": column " + std::to_string(options.column);
    if (!field(line, options.column, text)) {
      if (first_data_line) throw RateFileError(where + ": the line has fewer columns");
      throw RateFileError(where + ": missing (the line has fewer columns)");
    }
    double v = 0.0;
    if (!parseNumber(text, v)) {
      if (first_data_line) {  // a header row
        first_data_line = false;
        continue;
      }
      throw RateFileError(where + ": not a number '" + input::excerpt(text) + "'");
    }
    first_data_line = false;
    if (!std::isfinite(v)) throw RateFileError(where + ": not a finite number '" + input::excerpt(text) + "'");
    values.push_back(v);
  }
  return values;
}

std::string readTextColumnHeader(const std::string& path, int column) {
  std::ifstream in(path);
  if (!in) throw RateFileError(path + ": cannot open file");
  std::string line, text;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string::npos || line[start] == '#' || line[start] == '%') continue;
    double v = 0.0;
    if (field(line, column, text) && !parseNumber(text, v)) return text;
    return "";
  }
  return "";
}

std::vector<double> readBinaryFloat64(const std::string& path) {
  std::ifstream in = open(path);
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size % 8 != 0) {
    throw RateFileError(path + ": size " + std::to_string(size) + " bytes is not a multiple of 8 (float64 samples)");
  }
  in.seekg(0);
  std::vector<double> values(static_cast<std::size_t>(size / 8));
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) throw RateFileError(path + ": read error");
  for (std::size_t k = 0; k < values.size(); ++k) {
    std::uint64_t bits = 0;
    for (int b = 7; b >= 0; --b) bits = (bits << 8) | bytes[8 * k + static_cast<std::size_t>(b)];
    std::memcpy(&values[k], &bits, sizeof bits);  // little-endian file on any host
    if (!std::isfinite(values[k]))
      throw RateFileError(path + ": sample " + std::to_string(k) + ": not a finite number");
  }
  return values;
}

void requireSamples(const std::string& path, std::size_t have, std::size_t min, const std::string& why) {
  if (have < min) {
    throw RateFileError(path + ": " + std::to_string(have) + " samples; at least " + std::to_string(min) +
                        " are needed for " + why);
  }
}

}  // namespace nf::bench
