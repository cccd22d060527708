#include "nf/bench/imu_file.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <iterator>
#include <ostream>
#include <set>
#include <stdexcept>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "nf/core/enum_names.h"
#include "nf/core/units.h"
#include "nf/input/input_file.h"
#include "nf/input/output_file.h"

namespace nf::bench {
namespace {

constexpr std::size_t kColumnCount = std::size(kImuFileColumns);

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

// std::to_chars/from_chars: locale-independent, and the shortest form that reads back to the
// same double (so files are both exact and readable: 0.04, not 0.040000000000000001).
void appendNumber(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string numberText(double v) {
  std::string s;
  appendNumber(s, v);
  return s;
}

// Six significant digits: a step of 0.12 − 0.04 reads "0.08", not "0.07999999999999999".
std::string roundedText(double v) {
  return fmt::format("{:.6g}", v);
}

// Parses the whole token as a finite double; on failure returns the reason.
std::optional<std::string> parseFinite(std::string_view text, double& value) {
  if (text.empty()) return std::string("empty value");
  const auto res = std::from_chars(text.data(), text.data() + text.size(), value);
  const std::string quoted = "'" + input::excerpt(std::string(text)) + "'";
  if (res.ec == std::errc::result_out_of_range) return "out of range " + quoted;
  if (res.ec != std::errc() || res.ptr != text.data() + text.size()) return "not a number " + quoted;
  if (!std::isfinite(value)) return "not finite " + quoted;
  return std::nullopt;
}

std::string located(const std::string& source, std::size_t line, const std::string& what) {
  return source + ":" + std::to_string(line) + ": " + what;
}

struct MetadataProblem {
  std::string key;
  std::string reason;
};

// Range checks shared by reader and writer; each caller says where the offending key is.
std::optional<MetadataProblem> checkMetadata(const ImuFileMetadata& m) {
  if (!(m.rate_hz > 0.0) || !std::isfinite(m.rate_hz)) {
    return MetadataProblem{"rate_hz", "must be > 0, got " + numberText(m.rate_hz)};
  }
  if (m.profile == est::TableProfile::kContinuous &&
      (m.rotation_rate_deg_s == 0.0 || !std::isfinite(m.rotation_rate_deg_s))) {
    return MetadataProblem{"rotation_rate_deg_s", "must be non-zero for profile continuous"};
  }
  if (m.profile == est::TableProfile::kTwoPosition) {
    if (!(m.flip_duration_s > 0.0)) {
      return MetadataProblem{"flip_duration_s",
                             "must be > 0 for profile two-position, got " + numberText(m.flip_duration_s)};
    }
    if (!(m.flip_time_s >= 0.0)) {
      return MetadataProblem{"flip_time_s", "must be >= 0, got " + numberText(m.flip_time_s)};
    }
  }
  if (m.latitude_deg && !(std::abs(*m.latitude_deg) <= 90.0)) {
    return MetadataProblem{"latitude_deg", "must be in [-90, 90], got " + numberText(*m.latitude_deg)};
  }
  return std::nullopt;
}

const std::set<std::string, std::less<>>& knownKeys() {
  static const std::set<std::string, std::less<>> keys = {
      "format",      "rate_hz",         "latitude_deg", "height_m",         "profile",        "rotation_rate_deg_s",
      "flip_time_s", "flip_duration_s", "seed",         "true_heading_deg", "true_pitch_deg", "true_roll_deg"};
  return keys;
}

std::string expectedHeader() {
  std::string h;
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (i) h += ',';
    h += kImuFileColumns[i];
  }
  return h;
}

}  // namespace

// kSampled is a trial's recorded motion: it has a name for messages, but no IMU file declares it.
constexpr EnumNames<est::TableProfile, 4> kTableProfileNames = {{{est::TableProfile::kStatic, "static"},
                                                                 {est::TableProfile::kTwoPosition, "two-position"},
                                                                 {est::TableProfile::kContinuous, "continuous"},
                                                                 {est::TableProfile::kSampled, "sampled"}}};
static_assert(namesAreUnique(kTableProfileNames));

std::string_view tableProfileName(est::TableProfile profile) {
  return nameOf(kTableProfileNames, profile, "static");
}

std::optional<est::TableProfile> tableProfileFromName(std::string_view name) {
  const std::optional<est::TableProfile> profile = fromName(kTableProfileNames, name);
  if (profile == est::TableProfile::kSampled) return std::nullopt;
  return profile;
}

est::TableMotion ImuFileMetadata::tableMotion() const {
  switch (profile) {
    case est::TableProfile::kStatic:
      return est::TableMotion::fixed();
    case est::TableProfile::kTwoPosition:
      return est::TableMotion::twoPosition(flip_time_s, flip_duration_s);
    case est::TableProfile::kContinuous:
      return est::TableMotion::continuous(rotation_rate_deg_s * units::kRadPerDeg);
    case est::TableProfile::kSampled:
      throw std::logic_error("IMU file metadata: a recorded (sampled) table motion has no metadata form");
  }
  return est::TableMotion::fixed();
}

// ---------------------------------------------------------------------------------------------
// Writer

ImuFileWriter::ImuFileWriter(std::ostream& out, const ImuFileMetadata& m, std::string name)
    : out_(out), name_(std::move(name)) {
  if (auto problem = checkMetadata(m)) {
    throw ImuFileError(name_ + ": metadata " + problem->key + ": " + problem->reason);
  }
  std::string text;
  auto key = [&](std::string_view k, const std::string& v) {
    text.append("# ").append(k).append("=").append(v).append("\n");
  };
  key("format", std::string(kImuFileFormat));
  key("rate_hz", numberText(m.rate_hz));
  key("profile", std::string(tableProfileName(m.profile)));
  if (m.profile == est::TableProfile::kContinuous) key("rotation_rate_deg_s", numberText(m.rotation_rate_deg_s));
  if (m.profile == est::TableProfile::kTwoPosition) {
    key("flip_time_s", numberText(m.flip_time_s));
    key("flip_duration_s", numberText(m.flip_duration_s));
  }
  if (m.latitude_deg) key("latitude_deg", numberText(*m.latitude_deg));
  if (m.height_m) key("height_m", numberText(*m.height_m));
  if (m.seed) key("seed", std::to_string(*m.seed));
  if (m.true_heading_deg) key("true_heading_deg", numberText(*m.true_heading_deg));
  if (m.true_pitch_deg) key("true_pitch_deg", numberText(*m.true_pitch_deg));
  if (m.true_roll_deg) key("true_roll_deg", numberText(*m.true_roll_deg));
  for (const auto& [k, v] : m.extra) {
    if (knownKeys().count(k) || k.empty() || k.find_first_of("=\n\r") != std::string::npos ||
        v.find_first_of("\n\r") != std::string::npos) {
      throw ImuFileError(name_ + ": metadata key '" + k + "' cannot be written as an extra key");
    }
    key(k, v);
  }
  text += expectedHeader();
  text += '\n';
  out_ << text;
  if (!out_) throw ImuFileError(name_ + ": write failed");
}

void ImuFileWriter::write(const est::ImuSample& s) {
  const double values[kColumnCount] = {s.t,      s.dtheta.x(), s.dtheta.y(), s.dtheta.z(),
                                       s.dv.x(), s.dv.y(),     s.dv.z(),     s.table_angle * units::kDegPerRad};
  // One row is at most 8 × 24 characters; a stack buffer keeps the per-row cost allocation-free.
  char row[kColumnCount * 32];
  char* p = row;
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (!std::isfinite(values[i])) {
      throw ImuFileError(name_ + ": row " + std::to_string(rows_ + 1) + ": column " + std::string(kImuFileColumns[i]) +
                         ": not finite");
    }
    if (i) *p++ = ',';
    p = std::to_chars(p, row + sizeof row, values[i]).ptr;
  }
  *p++ = '\n';
  out_.write(row, p - row);
  if (!out_) throw ImuFileError(name_ + ": write failed");
  ++rows_;
}

void writeImuFile(const std::string& path, const ImuFileMetadata& metadata,
                  const std::vector<est::ImuSample>& samples) {
  try {
    input::OutputFile out(path, path);
    {
      ImuFileWriter writer(out.stream(), metadata, path);
      for (const est::ImuSample& s : samples) writer.write(s);
    }
    out.commit();
  } catch (const input::OutputError& e) {
    throw ImuFileError(e.what());
  }
}

// ---------------------------------------------------------------------------------------------
// Reader

ImuFileData parseImuFile(std::istream& in, const std::string& source, const ImuReadOptions& options) {
  ImuFileData data;
  ImuFileMetadata& m = data.metadata;
  std::map<std::string, std::size_t> key_lines;  // metadata key -> its line, for messages
  std::size_t header_columns = 0;
  std::size_t line_no = 0;
  bool any_line = false;
  std::string line;
  std::vector<std::string_view> fields;
  fields.reserve(kColumnCount + 4);

  auto meta_number = [&](std::string_view key, std::string_view value) {
    double v = 0.0;
    if (auto err = parseFinite(value, v)) {
      throw ImuFileError(located(source, line_no, "metadata " + std::string(key) + ": " + *err));
    }
    return v;
  };

  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view text = trim(line);
    if (!text.empty()) any_line = true;
    if (text.empty()) continue;

    if (text.front() == '#') {
      if (header_columns) {
        throw ImuFileError(located(source, line_no, "comment lines are allowed only before the header row"));
      }
      const std::string_view body = trim(text.substr(1));
      const auto eq = body.find('=');
      if (eq == std::string_view::npos) continue;  // a free-text comment
      const std::string key(trim(body.substr(0, eq)));
      const std::string_view value = trim(body.substr(eq + 1));
      if (key.empty()) throw ImuFileError(located(source, line_no, "metadata line without a key"));
      if (!key_lines.emplace(key, line_no).second) {
        throw ImuFileError(located(source, line_no, "metadata " + input::excerpt(key) + ": given twice"));
      }
      if (key == "format") {
        if (value != kImuFileFormat) {
          throw ImuFileError(located(source, line_no,
                                     "metadata format: expected '" + std::string(kImuFileFormat) + "', got '" +
                                         input::excerpt(std::string(value)) + "'"));
        }
      } else if (key == "rate_hz") {
        m.rate_hz = meta_number(key, value);
      } else if (key == "profile") {
        const auto p = tableProfileFromName(value);
        if (!p) {
          throw ImuFileError(located(source, line_no,
                                     "metadata profile: must be static, two-position or "
                                     "continuous, got '" +
                                         input::excerpt(std::string(value)) + "'"));
        }
        m.profile = *p;
      } else if (key == "rotation_rate_deg_s") {
        m.rotation_rate_deg_s = meta_number(key, value);
      } else if (key == "flip_time_s") {
        m.flip_time_s = meta_number(key, value);
      } else if (key == "flip_duration_s") {
        m.flip_duration_s = meta_number(key, value);
      } else if (key == "latitude_deg") {
        m.latitude_deg = meta_number(key, value);
      } else if (key == "height_m") {
        m.height_m = meta_number(key, value);
      } else if (key == "true_heading_deg") {
        m.true_heading_deg = meta_number(key, value);
      } else if (key == "true_pitch_deg") {
        m.true_pitch_deg = meta_number(key, value);
      } else if (key == "true_roll_deg") {
        m.true_roll_deg = meta_number(key, value);
      } else if (key == "seed") {
        std::uint64_t seed = 0;
        const auto res = std::from_chars(value.data(), value.data() + value.size(), seed);
        if (value.empty() || res.ec != std::errc() || res.ptr != value.data() + value.size()) {
          throw ImuFileError(
              located(source, line_no,
                      "metadata seed: not an unsigned 64-bit integer '" + input::excerpt(std::string(value)) + "'"));
        }
        m.seed = seed;
      } else {
        m.extra.emplace(key, std::string(value));
      }
      continue;
    }

    // Split on commas without copying: the views point into `line`.
    fields.clear();
    std::size_t start = 0;
    while (true) {
      const auto comma = text.find(',', start);
      fields.push_back(
          trim(text.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }

    if (!header_columns) {
      bool ok = fields.size() >= kColumnCount;
      for (std::size_t i = 0; ok && i < kColumnCount; ++i) ok = fields[i] == kImuFileColumns[i];
      if (!ok) {
        throw ImuFileError(located(
            source, line_no,
            "missing header row '" + expectedHeader() + "' (found '" + input::excerpt(std::string(text), 80) + "')"));
      }
      for (const char* required : {"format", "rate_hz", "profile"}) {
        if (!key_lines.count(required)) {
          throw ImuFileError(located(source, line_no,
                                     std::string("missing metadata line '# ") + required + "=...' before the header"));
        }
      }
      if (m.profile == est::TableProfile::kContinuous && !key_lines.count("rotation_rate_deg_s")) {
        throw ImuFileError(located(source, line_no, "missing metadata rotation_rate_deg_s (profile continuous)"));
      }
      if (m.profile == est::TableProfile::kTwoPosition &&
          (!key_lines.count("flip_time_s") || !key_lines.count("flip_duration_s"))) {
        throw ImuFileError(
            located(source, line_no, "missing metadata flip_time_s / flip_duration_s (profile two-position)"));
      }
      if (auto problem = checkMetadata(m)) {
        throw ImuFileError(
            located(source, key_lines[problem->key], "metadata " + problem->key + ": " + problem->reason));
      }
      header_columns = fields.size();
      continue;
    }

    if (fields.size() != header_columns) {
      throw ImuFileError(
          located(source, line_no,
                  "expected " + std::to_string(header_columns) + " columns, found " + std::to_string(fields.size())));
    }
    double v[kColumnCount];
    for (std::size_t i = 0; i < kColumnCount; ++i) {
      if (auto err = parseFinite(fields[i], v[i])) {
        throw ImuFileError(located(source, line_no, "column " + std::string(kImuFileColumns[i]) + ": " + *err));
      }
    }
    est::ImuSample s;
    s.t = v[0];
    s.dtheta = {v[1], v[2], v[3]};
    s.dv = {v[4], v[5], v[6]};
    s.table_angle = v[7] * units::kRadPerDeg;
    s.seq = data.samples.size();
    if (data.samples.empty()) {
      s.dt = 1.0 / m.rate_hz;
    } else {
      const double t_prev = data.samples.back().t;
      if (!(s.t > t_prev)) {
        throw ImuFileError(
            located(source, line_no,
                    "column t_s: time not increasing (" + numberText(s.t) + " after " + numberText(t_prev) + ")"));
      }
      s.dt = s.t - t_prev;
      // Held to the stated rate: a missing second of rows otherwise shifts the heading by tenths
      // of a degree with nothing to show for it.
      const double periods = s.dt * m.rate_hz;
      if (periods < 0.5) {
        throw ImuFileError(
            located(source, line_no,
                    "column t_s: step " + roundedText(s.dt) + " s after " + roundedText(t_prev) +
                        " is shorter than half the sample period 1/rate_hz = " + roundedText(1.0 / m.rate_hz) + " s"));
      }
      if (periods > 1.5) {
        const auto missing = static_cast<std::uint64_t>(std::min(std::round(periods) - 1.0, 1e18));
        if (!options.allow_gaps) {
          throw ImuFileError(located(source, line_no,
                                     "column t_s: time gap of " + roundedText(s.dt) + " s after " +
                                         roundedText(t_prev) + " (about " + std::to_string(missing) +
                                         " rows missing at rate_hz = " + roundedText(m.rate_hz) +
                                         "; align --allow-gaps accepts gaps)"));
        }
        data.gaps.push_back({line_no, t_prev, s.t, missing});
      }
    }
    data.samples.push_back(s);
  }
  if (in.bad()) throw ImuFileError(source + ": read error");
  if (!any_line) throw ImuFileError(source + ": empty file");
  if (!header_columns) throw ImuFileError(source + ": missing header row '" + expectedHeader() + "'");
  if (data.samples.empty()) throw ImuFileError(source + ": no data rows after the header");
  return data;
}

ImuFileData readImuFile(const std::string& path, const ImuReadOptions& options) {
  std::ifstream in;
  try {
    in = input::openInputFile(path, "IMU file", input::kMaxDataFileBytes);
  } catch (const input::InputError& e) {
    throw ImuFileError(e.what());
  }
  return parseImuFile(in, path, options);
}

}  // namespace nf::bench
