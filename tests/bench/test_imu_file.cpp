// IMU file format nfbench-imu-1: exact round trip and one-line refusals of bad input.
#include "nf/bench/imu_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "nf/core/units.h"
#include "nf/estimation/imu_simulator.h"
#include "nf/estimation/parameters.h"

namespace nf::bench {
namespace {

// The bits, not the values: the round trip must be exact, and == would also pass -0 for +0.
bool sameBits(double a, double b) {
  static_assert(sizeof(double) == sizeof(std::uint64_t));
  std::uint64_t x = 0, y = 0;
  std::memcpy(&x, &a, sizeof a);
  std::memcpy(&y, &b, sizeof b);
  return x == y;
}

ImuFileMetadata simulatedMetadata() {
  ImuFileMetadata m;
  m.rate_hz = 25.0;
  m.profile = est::TableProfile::kContinuous;
  m.rotation_rate_deg_s = 10.0;
  m.latitude_deg = 28.22;
  m.height_m = 55.5;
  m.seed = std::numeric_limits<std::uint64_t>::max();
  m.true_heading_deg = 123.456789012345678;
  m.true_pitch_deg = -0.3;
  m.true_roll_deg = 0.1 + 0.2;  // not representable in few digits: 0.30000000000000004
  m.extra["operator"] = "lab 3, bench A";
  return m;
}

std::vector<est::ImuSample> simulatedSamples(int n) {
  const est::Parameters p = est::Parameters::reference();
  est::SimulationConfig c;
  c.site = p.site;
  c.errors = p.imu;
  c.sample_rate = 25.0;
  c.motion = est::TableMotion::continuous(p.schedule.rotation_rate);
  c.table_heading = 1.0;
  est::ImuSimulator sim(c, 77);
  std::vector<est::ImuSample> out;
  for (int k = 0; k < n; ++k) out.push_back(sim.next());
  return out;
}

std::string writeToString(const ImuFileMetadata& m, const std::vector<est::ImuSample>& samples) {
  std::ostringstream out;
  ImuFileWriter writer(out, m, "test");
  for (const auto& s : samples) writer.write(s);
  EXPECT_EQ(writer.rows(), samples.size());
  return out.str();
}

void expectSameSamples(const std::vector<est::ImuSample>& a, const std::vector<est::ImuSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SCOPED_TRACE("sample " + std::to_string(k));
    EXPECT_TRUE(sameBits(a[k].t, b[k].t));
    EXPECT_TRUE(sameBits(a[k].dt, b[k].dt)) << a[k].dt << " vs " << b[k].dt;
    EXPECT_EQ(a[k].seq, b[k].seq);
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(sameBits(a[k].dtheta[i], b[k].dtheta[i]));
      EXPECT_TRUE(sameBits(a[k].dv[i], b[k].dv[i]));
    }
    // Stored in degrees: the two conversions may each round once.
    EXPECT_NEAR(a[k].table_angle, b[k].table_angle,
                4.0 * std::numeric_limits<double>::epsilon() * std::abs(a[k].table_angle));
  }
}

TEST(ImuFile, SimulatedDataRoundTripsBitForBit) {
  const std::vector<est::ImuSample> samples = simulatedSamples(3000);
  const ImuFileMetadata m = simulatedMetadata();
  std::istringstream in(writeToString(m, samples));
  const ImuFileData back = parseImuFile(in, "mem");
  expectSameSamples(samples, back.samples);

  const ImuFileMetadata& r = back.metadata;
  EXPECT_EQ(r.rate_hz, 25.0);
  EXPECT_EQ(r.profile, est::TableProfile::kContinuous);
  EXPECT_EQ(r.rotation_rate_deg_s, 10.0);
  EXPECT_EQ(r.latitude_deg, m.latitude_deg);
  EXPECT_EQ(r.height_m, m.height_m);
  EXPECT_EQ(r.seed, m.seed);
  EXPECT_EQ(r.true_heading_deg, m.true_heading_deg);
  EXPECT_EQ(r.true_pitch_deg, m.true_pitch_deg);
  EXPECT_EQ(r.true_roll_deg, m.true_roll_deg);
  EXPECT_EQ(r.extra, m.extra);
  const est::TableMotion motion = r.tableMotion();
  EXPECT_EQ(motion.profile, est::TableProfile::kContinuous);
  EXPECT_DOUBLE_EQ(motion.rotation_rate, 10.0 * units::kRadPerDeg);
}

TEST(ImuFile, ExtremeValuesRoundTrip) {
  const double values[] = {5e-324,    -2.2250738585072014e-308, 1.7976931348623157e308, -0.0, 0.1,
                           1.0 / 3.0, -123456789.123456789,     6.02214076e23};
  std::vector<est::ImuSample> samples;
  double t = 1e-9;
  for (double v : values) {
    est::ImuSample s;
    s.t = t;
    t += 1e-9;  // one period of rate_hz, as the reader requires
    s.dtheta = {v, -v, v * 0.5};
    s.dv = {v, 0.0, -v};
    samples.push_back(s);
  }
  ImuFileMetadata m;
  m.rate_hz = 1e9;
  std::istringstream in(writeToString(m, samples));
  const ImuFileData back = parseImuFile(in, "mem");
  ASSERT_EQ(back.samples.size(), samples.size());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    EXPECT_TRUE(sameBits(back.samples[k].t, samples[k].t)) << k;
    for (int i = 0; i < 3; ++i) {
      EXPECT_TRUE(sameBits(back.samples[k].dtheta[i], samples[k].dtheta[i])) << k;
      EXPECT_TRUE(sameBits(back.samples[k].dv[i], samples[k].dv[i])) << k;
    }
  }
  // dt is rebuilt from the time column: 1/rate first, then the differences.
  EXPECT_EQ(back.samples[0].dt, 1e-9);
  EXPECT_EQ(back.samples[1].dt, samples[1].t - samples[0].t);
}

TEST(ImuFile, FileRoundTripAndLayout) {
  const std::string path = ::testing::TempDir() + "nf_imu_file_test.csv";
  const std::vector<est::ImuSample> samples = simulatedSamples(10);
  ImuFileMetadata m;
  m.rate_hz = 25.0;
  m.profile = est::TableProfile::kTwoPosition;
  m.flip_time_s = 300.0;
  m.flip_duration_s = 18.0;
  writeImuFile(path, m, samples);
  const ImuFileData back = readImuFile(path);
  expectSameSamples(samples, back.samples);
  EXPECT_EQ(back.metadata.profile, est::TableProfile::kTwoPosition);
  EXPECT_EQ(back.metadata.flip_time_s, 300.0);
  EXPECT_EQ(back.metadata.flip_duration_s, 18.0);
  EXPECT_FALSE(back.metadata.latitude_deg.has_value());
  EXPECT_FALSE(back.metadata.seed.has_value());
  EXPECT_TRUE(back.metadata.extra.empty());

  // The layout other tools rely on: metadata comments, then the exact header, then rows.
  std::istringstream text(writeToString(m, samples));
  std::string line;
  std::getline(text, line);
  EXPECT_EQ(line, "# format=nfbench-imu-1");
  while (std::getline(text, line) && line.rfind("# ", 0) == 0) {
  }
  EXPECT_EQ(line, "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg");
  std::getline(text, line);
  EXPECT_EQ(line.rfind("0.04,", 0), 0u) << line;  // shortest exact form, not 0.040000000000000001
  std::remove(path.c_str());
}

// --- refusals ---------------------------------------------------------------------------------

constexpr const char* kGoodHead =
    "# format=nfbench-imu-1\n"
    "# rate_hz=25\n"
    "# profile=static\n"
    "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg\n";
constexpr const char* kRow1 = "0.04,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n";
constexpr const char* kRow2 = "0.08,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n";

std::string errorOf(const std::string& text, const std::string& name = "imu.csv") {
  std::istringstream in(text);
  try {
    parseImuFile(in, name);
  } catch (const ImuFileError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << "not one line: " << what;
    return what;
  }
  ADD_FAILURE() << "accepted:\n" << text;
  return {};
}

TEST(ImuFileRefuses, NonNumberNamesFileLineAndColumn) {
  // Header on line 4, good rows on lines 5..16, the bad row on line 17.
  std::string text = kGoodHead;
  std::string rows;
  for (int k = 1; k <= 12; ++k) {
    rows += std::to_string(0.04 * k) + ",1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n";
  }
  text += rows;
  text += "0.6,1e-6,2e-6,3e-6,0.001,abc,-0.39,0\n";  // line 17
  EXPECT_EQ(errorOf(text), "imu.csv:17: column dv_y_m_s: not a number 'abc'");
}

TEST(ImuFileRefuses, NanAndInfinity) {
  EXPECT_EQ(errorOf(std::string(kGoodHead) + "0.04,nan,0,0,0,0,0,0\n"),
            "imu.csv:5: column dtheta_x_rad: not finite 'nan'");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + "0.08,0,0,0,0,0,-inf,0\n"),
            "imu.csv:6: column dv_z_m_s: not finite '-inf'");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + "0.04,0,0,0,0,0,0,1e999\n"),
            "imu.csv:5: column table_angle_deg: out of range '1e999'");
}

TEST(ImuFileRefuses, PartialNumbersAndEmptyFields) {
  EXPECT_EQ(errorOf(std::string(kGoodHead) + "0.04,1e-6x,0,0,0,0,0,0\n"),
            "imu.csv:5: column dtheta_x_rad: not a number '1e-6x'");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + "0.04,0,,0,0,0,0,0\n"), "imu.csv:5: column dtheta_y_rad: empty value");
}

TEST(ImuFileRefuses, WrongColumnCount) {
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + "0.08,0,0,0,0,0,0\n"), "imu.csv:6: expected 8 columns, found 7");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + "0.04,0,0,0,0,0,0,0,9\n"), "imu.csv:5: expected 8 columns, found 9");
}

TEST(ImuFileRefuses, NonIncreasingTime) {
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + kRow1),
            "imu.csv:6: column t_s: time not increasing (0.04 after 0.04)");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow2 + kRow1),
            "imu.csv:6: column t_s: time not increasing (0.04 after 0.08)");
}

TEST(ImuFileRefuses, TimeGapsAgainstTheRate) {
  // 25 Hz: rows 0.04 s apart; 0.12 after 0.04 leaves out one row (the 0.08 s one).
  const std::string gap = std::string(kGoodHead) + kRow1 + "0.12,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n";
  EXPECT_EQ(errorOf(gap),
            "imu.csv:6: column t_s: time gap of 0.08 s after 0.04 (about 1 rows missing at rate_hz = 25; "
            "align --allow-gaps accepts gaps)");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + "1000.04,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n").substr(0, 60),
            "imu.csv:6: column t_s: time gap of 1000 s after 0.04 (about ");
  // Up to 1.5 periods is jitter, not a gap; below half a period the rate is not the file's.
  std::istringstream jitter(std::string(kGoodHead) + kRow1 + "0.099,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n");
  EXPECT_EQ(parseImuFile(jitter, "imu.csv").samples.size(), 2u);
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + "0.059,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n"),
            "imu.csv:6: column t_s: step 0.019 s after 0.04 is shorter than half the sample period 1/rate_hz = "
            "0.04 s");

  std::istringstream in(gap + "0.16,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n2.16,1e-6,2e-6,3e-6,0.001,0.002,-0.39,0\n");
  ImuReadOptions options;
  options.allow_gaps = true;
  const ImuFileData data = parseImuFile(in, "imu.csv", options);
  ASSERT_EQ(data.gaps.size(), 2u);
  EXPECT_EQ(data.samples.size(), 4u);
  EXPECT_EQ(data.gaps[0].line, 6u);
  EXPECT_EQ(data.gaps[0].missing_samples, 1u);
  EXPECT_EQ(data.gaps[1].line, 8u);
  EXPECT_EQ(data.gaps[1].missing_samples, 49u);
  EXPECT_DOUBLE_EQ(data.gaps[1].t_after_s - data.gaps[1].t_before_s, 2.0);
  EXPECT_DOUBLE_EQ(data.samples[3].dt, 2.0);  // the filter sees the gap's length
}

TEST(ImuFileRefuses, MissingHeader) {
  const std::string no_header = "# format=nfbench-imu-1\n# rate_hz=25\n# profile=static\n";
  EXPECT_EQ(errorOf(no_header + kRow1).rfind("imu.csv:4: missing header row 't_s,dtheta_x_rad,", 0), 0u);
  EXPECT_EQ(errorOf(no_header).rfind("imu.csv: missing header row", 0), 0u);
  const std::string renamed = no_header + "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x,dv_y,dv_z,table_angle_deg\n";
  EXPECT_EQ(errorOf(renamed + kRow1).rfind("imu.csv:4: missing header row", 0), 0u);
}

TEST(ImuFileRefuses, EmptyFileAndNoRows) {
  EXPECT_EQ(errorOf(""), "imu.csv: empty file");
  EXPECT_EQ(errorOf("\n  \n\r\n"), "imu.csv: empty file");
  EXPECT_EQ(errorOf(kGoodHead), "imu.csv: no data rows after the header");
}

TEST(ImuFileRefuses, BadOrMissingMetadata) {
  const std::string header = "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg\n";
  EXPECT_EQ(errorOf("# rate_hz=25\n# profile=static\n" + header + kRow1),
            "imu.csv:3: missing metadata line '# format=...' before the header");
  EXPECT_EQ(errorOf("# format=nfbench-imu-2\n"),
            "imu.csv:1: metadata format: expected 'nfbench-imu-1', got 'nfbench-imu-2'");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# rate_hz=fast\n"), "imu.csv:2: metadata rate_hz: not a number 'fast'");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# rate_hz=-25\n# profile=static\n" + header + kRow1),
            "imu.csv:2: metadata rate_hz: must be > 0, got -25");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# profile=spinning\n"),
            "imu.csv:2: metadata profile: must be static, two-position or continuous, got 'spinning'");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# rate_hz=25\n# rate_hz=50\n"),
            "imu.csv:3: metadata rate_hz: given twice");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# rate_hz=25\n# profile=continuous\n" + header + kRow1),
            "imu.csv:4: missing metadata rotation_rate_deg_s (profile continuous)");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# flip_duration_s=0\n# rate_hz=25\n# profile=two-position\n"
                    "# flip_time_s=300\n" +
                    header + kRow1),
            "imu.csv:2: metadata flip_duration_s: must be > 0 for profile two-position, got 0");
  EXPECT_EQ(errorOf("# format=nfbench-imu-1\n# rate_hz=25\n# seed=-1\n"),
            "imu.csv:3: metadata seed: not an unsigned 64-bit integer '-1'");
  EXPECT_EQ(errorOf(std::string(kGoodHead) + kRow1 + "# late=1\n"),
            "imu.csv:6: comment lines are allowed only before the header row");
}

TEST(ImuFileRefuses, UnreadableFile) {
  try {
    readImuFile("/nonexistent/dir/imu.csv");
    FAIL() << "accepted a missing file";
  } catch (const ImuFileError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/dir/imu.csv: cannot read IMU file: No such file or directory");
  }
}

TEST(ImuFileAccepts, FreeCommentsBlankLinesCrlfAndExtraColumns) {
  const std::string text =
      "# nfbench simulated data\r\n"
      "# format = nfbench-imu-1\r\n"
      "# rate_hz=25\r\n"
      "# profile=static\r\n"
      "\r\n"
      "t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg,temp_c\r\n"
      "0.04,1e-6,2e-6,3e-6,0.001,0.002,-0.39,180,21.5\r\n"
      "\r\n";
  std::istringstream in(text);
  const ImuFileData d = parseImuFile(in, "crlf.csv");
  ASSERT_EQ(d.samples.size(), 1u);
  EXPECT_EQ(d.samples[0].dv.z(), -0.39);
  EXPECT_DOUBLE_EQ(d.samples[0].table_angle, units::kPi);
  EXPECT_EQ(d.samples[0].dt, 0.04);
}

TEST(ImuFileWriterRefuses, NonFiniteSampleAndBadMetadata) {
  std::ostringstream out;
  ImuFileMetadata m;
  m.rate_hz = 25.0;
  ImuFileWriter w(out, m, "out.csv");
  est::ImuSample s;
  s.t = 0.04;
  s.dv.y() = std::numeric_limits<double>::quiet_NaN();
  try {
    w.write(s);
    FAIL() << "wrote NaN";
  } catch (const ImuFileError& e) {
    EXPECT_STREQ(e.what(), "out.csv: row 1: column dv_y_m_s: not finite");
  }
  m.rate_hz = 0.0;
  EXPECT_THROW(ImuFileWriter(out, m, "out.csv"), ImuFileError);
  m.rate_hz = 25.0;
  m.extra["rate_hz"] = "50";  // would duplicate a known key
  EXPECT_THROW(ImuFileWriter(out, m, "out.csv"), ImuFileError);
}

TEST(ImuFile, ProfileNames) {
  for (auto p : {est::TableProfile::kStatic, est::TableProfile::kTwoPosition, est::TableProfile::kContinuous}) {
    EXPECT_EQ(tableProfileFromName(tableProfileName(p)), p);
  }
  EXPECT_EQ(tableProfileName(est::TableProfile::kTwoPosition), "two-position");
  EXPECT_FALSE(tableProfileFromName("Static").has_value());
}

}  // namespace
}  // namespace nf::bench
