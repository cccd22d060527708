#include "nf/estimation/earth.h"

#include <cmath>

namespace nf::est {

double normalGravity(double latitude, double height) {
  // Somigliana closed form with WGS-84 constants, plus the free-air gradient (docs/theory.md §1.3).
  constexpr double kGammaEquator = 9.7803253359;
  constexpr double kSomiglianaK = 0.00193185265241;
  constexpr double kEccentricitySquared = 0.00669437999013;
  constexpr double kFreeAirGradient = 3.086e-6;  // 1/s^2
  const double s2 = std::sin(latitude) * std::sin(latitude);
  return kGammaEquator * (1.0 + kSomiglianaK * s2) / std::sqrt(1.0 - kEccentricitySquared * s2) -
         kFreeAirGradient * height;
}

Eigen::Vector3d earthRateNed(double latitude) {
  return {kEarthRate * std::cos(latitude), 0.0, -kEarthRate * std::sin(latitude)};
}

Eigen::Vector3d specificForceAtRestNed(double latitude, double height) {
  return {0.0, 0.0, -normalGravity(latitude, height)};
}

}  // namespace nf::est
