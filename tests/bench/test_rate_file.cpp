#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "nf/bench/rate_file.h"

using namespace nf::bench;

namespace {
std::string write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << text;
  return path;
}
std::string errorOf(const std::string& path, int column = 1) {
  try {
    readTextColumn(path, {column});
  } catch (const RateFileError& e) {
    return e.what();
  }
  return "";
}
std::string binary(const std::string& name, const std::vector<double>& v) {
  std::string bytes;
  for (double x : v) {
    unsigned char b[8];
    std::uint64_t bits;
    std::memcpy(&bits, &x, 8);
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(bits >> (8 * i));
    bytes.append(reinterpret_cast<char*>(b), 8);
  }
  return write(name, bytes);
}
}  // namespace

TEST(RateFile, ReadsTheChosenColumnSkippingHeaderCommentsAndBlankLines) {
  const auto path = write("ok.csv", "# gyro x, y\n\ntime,x,y\r\n0.1,1.5,-2\n0.2, 2.5e-3 ,4\n% note\n0.3\t3\t5\n");
  EXPECT_EQ(readTextColumn(path, {2}), (std::vector<double>{1.5, 2.5e-3, 3}));
  EXPECT_EQ(readTextColumn(path, {3}), (std::vector<double>{-2, 4, 5}));
  const auto plain = write("plain.txt", "1\n2\n+3\n");
  EXPECT_EQ(readTextColumn(plain), (std::vector<double>{1, 2, 3}));
}

TEST(RateFile, RefusesBadValuesWithLineAndColumn) {
  const auto text = write("bad.csv", "t,x\n1,2\n2,abc\n");
  EXPECT_EQ(errorOf(text, 2), text + ":3: column 2: not a number 'abc'");
  const auto nan = write("nan.csv", "1\nnan\n");
  EXPECT_EQ(errorOf(nan), nan + ":2: column 1: not a finite number 'nan'");
  const auto short_line = write("short.csv", "1,2\n3\n");
  EXPECT_EQ(errorOf(short_line, 2), short_line + ":2: column 2: missing (the line has fewer columns)");
  EXPECT_NE(errorOf(testing::TempDir() + "/does-not-exist.csv").find("cannot read rate file: No such file"),
            std::string::npos);
}

TEST(RateFile, BinaryIsLittleEndianFloat64AndRefusesBadSizeOrNaN) {
  const std::vector<double> v = {1.0, -2.5, 3e-300};
  EXPECT_EQ(readBinaryFloat64(binary("ok.bin", v)), v);
  const auto odd = write("odd.bin", std::string(12, '\0'));
  EXPECT_THROW(readBinaryFloat64(odd), RateFileError);
  const auto nan = binary("nan.bin", {1.0, 2.0, std::numeric_limits<double>::quiet_NaN()});
  try {
    readBinaryFloat64(nan);
    FAIL();
  } catch (const RateFileError& e) {
    EXPECT_EQ(std::string(e.what()), nan + ": sample 2: not a finite number");
  }
}

TEST(RateFile, TooShortNamesTheMinimum) {
  try {
    requireSamples("g.csv", 5, 18, "one octave cluster with 9 clusters");
    FAIL();
  } catch (const RateFileError& e) {
    EXPECT_EQ(std::string(e.what()), "g.csv: 5 samples; at least 18 are needed for one octave cluster with 9 clusters");
  }
}
