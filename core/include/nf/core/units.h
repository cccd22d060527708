#pragma once
// Lab units <-> SI. Everything inside estimation/ is SI (rad, rad/s, m/s^2, s); these factors are
// used only where values cross an edge (parameter files, CLI, reports). The factors are exact
// (docs/theory.md §1.5), not rounded literals.
#include <optional>
#include <string>
#include <string_view>

namespace nf::units {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;  // one turn [rad]
inline constexpr double kRadPerDeg = kPi / 180.0;
inline constexpr double kDegPerRad = 180.0 / kPi;
inline constexpr double kSecondsPerHour = 3600.0;
inline constexpr double kStandardGravity = 9.80665;  // m/s^2, defines the µg

// One lab unit expressed in SI.
inline constexpr double kDegPerHour = kRadPerDeg / kSecondsPerHour;   // -> rad/s
inline constexpr double kDegPerRootHour = kRadPerDeg / 60.0;          // ARW -> rad/sqrt(s)
inline constexpr double kDegPerHourPerRootHz = kDegPerHour;           // ARW -> rad/sqrt(s)
inline constexpr double kDegPerHourPerRootHour = kDegPerHour / 60.0;  // RRW -> rad/s^1.5
inline constexpr double kDegPerHourPerRootSecond = kDegPerHour;       // RRW -> rad/s^1.5
inline constexpr double kMicroG = 1e-6 * kStandardGravity;            // -> m/s^2
inline constexpr double kMicroGPerRootHz = kMicroG;                   // VRW -> m/s/sqrt(s)
inline constexpr double kDegPerSecond = kRadPerDeg;                   // -> rad/s
inline constexpr double kMillisecond = 1e-3;                          // -> s
inline constexpr double kPartsPerMillion = 1e-6;                      // ppm -> ratio

/// The rate units a person may name for a gyro rate (an Allan input's --units or column header, an
/// IMU profile's signal, the Allan tab's choice), with one unit of each in rad/s. One table, so
/// every reader accepts the same names with the same factors.
struct RateUnit {
  std::string_view name;
  double rad_s;
};
inline constexpr RateUnit kRateUnits[] = {{"deg/h", kDegPerHour}, {"deg/s", kDegPerSecond}, {"rad/s", 1.0}};

/// One `name` (a kRateUnits name) in rad/s; nullopt for any other text.
constexpr std::optional<double> rateUnitToSi(std::string_view name) {
  for (const RateUnit& u : kRateUnits) {
    if (u.name == name) return u.rad_s;
  }
  return std::nullopt;
}

/// "deg/h, deg/s, rad/s": the names for an "is not one of" message.
inline std::string rateUnitNames() {
  std::string out;
  for (const RateUnit& u : kRateUnits) out += (out.empty() ? "" : ", ") + std::string(u.name);
  return out;
}

constexpr double degToRad(double deg) {
  return deg * kRadPerDeg;
}
constexpr double radToDeg(double rad) {
  return rad * kDegPerRad;
}

}  // namespace nf::units
