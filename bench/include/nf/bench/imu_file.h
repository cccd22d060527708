#pragma once
// IMU data files (format nfbench-imu-1): text CSV of angle and velocity increments, written by
// `nfbench simulate-imu`, read by `nfbench align`. Full description: docs/imu-file-format.md.
//
//   # format=nfbench-imu-1
//   # rate_hz=25
//   # ... more `# key=value` metadata lines ...
//   t_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dv_x_m_s,dv_y_m_s,dv_z_m_s,table_angle_deg
//   0.04,2.57e-06,...
//
// Numbers are written in the shortest form that reads back to the identical double, so a
// write/read round trip reproduces t, dtheta and dv bit for bit (the table angle is stored in
// degrees: exact in degrees, within 1 ulp in radians).
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "nf/estimation/imu_sample.h"
#include "nf/estimation/table_motion.h"

namespace nf::bench {

/// A malformed or unreadable IMU file. what() is one line "<file>:<line>: <reason>" (the line is
/// omitted where the problem is the file as a whole), naming the column or metadata key.
class ImuFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr std::string_view kImuFileFormat = "nfbench-imu-1";
/// The required header columns, in order. Readers ignore further columns after these.
inline constexpr std::string_view kImuFileColumns[] = {"t_s",      "dtheta_x_rad", "dtheta_y_rad", "dtheta_z_rad",
                                                       "dv_x_m_s", "dv_y_m_s",     "dv_z_m_s",     "table_angle_deg"};

/// "static", "two-position", "continuous" (the CLI's and the file's spelling).
std::string_view tableProfileName(est::TableProfile profile);
/// Inverse of tableProfileName; nullopt for any other string.
std::optional<est::TableProfile> tableProfileFromName(std::string_view name);

/// The `# key=value` lines, typed. Lab units at this edge, as the key names say.
struct ImuFileMetadata {
  double rate_hz = 0.0;  ///< required, > 0: nominal sample rate (sets dt of the first sample)
  est::TableProfile profile = est::TableProfile::kStatic;  ///< required
  double rotation_rate_deg_s = 0.0;                        ///< required when profile is continuous
  double flip_time_s = 0.0;                                ///< required when profile is two-position
  double flip_duration_s = 0.0;                            ///< required when profile is two-position (> 0)
  std::optional<double> latitude_deg;
  std::optional<double> height_m;
  std::optional<std::uint64_t> seed;  ///< simulated data only
  /// Truth of a simulated run (attitude of the table-zero frame); absent for real recordings.
  std::optional<double> true_heading_deg;
  std::optional<double> true_pitch_deg;
  std::optional<double> true_roll_deg;
  /// Keys this version does not know, kept verbatim (written after the known keys).
  std::map<std::string, std::string> extra;

  /// The table motion in SI (start angle 0; the table_angle column holds the measured angle).
  est::TableMotion tableMotion() const;
};

/// A step of the time column longer than 1.5 sample periods: rows are missing before `line`.
struct ImuTimeGap {
  std::size_t line = 0;  ///< the row after the gap
  double t_before_s = 0.0;
  double t_after_s = 0.0;
  std::uint64_t missing_samples = 0;  ///< round((t_after − t_before)·rate_hz) − 1
};

struct ImuFileData {
  ImuFileMetadata metadata;
  /// seq = row index from 0; dt = t_k − t_{k−1}, and 1/rate_hz for the first row.
  std::vector<est::ImuSample> samples;
  /// Only with ImuReadOptions::allow_gaps (otherwise a gap is an ImuFileError).
  std::vector<ImuTimeGap> gaps;
};

/// How strictly the time column is held to rate_hz (docs/imu-file-format.md "Time column"):
/// a step shorter than half a period is always refused; a step longer than 1.5 periods (missing
/// rows) is refused unless allow_gaps, when it is listed in ImuFileData::gaps.
struct ImuReadOptions {
  bool allow_gaps = false;
};

/// Streams a file: the metadata and header on construction, then one row per write().
/// Throws ImuFileError on invalid metadata or a non-finite sample value (never writes a file the
/// reader would refuse), and on a stream failure. `name` only labels error messages.
class ImuFileWriter {
 public:
  ImuFileWriter(std::ostream& out, const ImuFileMetadata& metadata, std::string name = "imu file");
  void write(const est::ImuSample& sample);
  std::uint64_t rows() const { return rows_; }

 private:
  std::ostream& out_;
  std::string name_;
  std::uint64_t rows_ = 0;
};

/// Write a whole file at `path` through input::OutputFile: the old file stays until the new one is
/// complete; `-` is stdout.
void writeImuFile(const std::string& path, const ImuFileMetadata& metadata, const std::vector<est::ImuSample>& samples);

/// Parse a file's contents; `source` is the name used in error messages (usually the path).
ImuFileData parseImuFile(std::istream& in, const std::string& source, const ImuReadOptions& options = {});
/// Open and parse `path`; a file that cannot be opened, is not a regular file or is larger than
/// input::kMaxDataFileBytes is an ImuFileError too.
ImuFileData readImuFile(const std::string& path, const ImuReadOptions& options = {});

}  // namespace nf::bench
