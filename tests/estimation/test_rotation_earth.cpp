#include <cmath>

#include <gtest/gtest.h>

#include "nf/core/units.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/earth.h"
#include "nf/estimation/rotation.h"

using namespace nf::est;
using nf::units::degToRad;

TEST(Earth, GravityAndEarthRateAtBenchLatitudeMatchEstimationMd) {
  // docs/theory.md §1.3 quotes these values at L = 28.22° N.
  const double lat = degToRad(28.22);
  EXPECT_NEAR(normalGravity(lat, 0.0), 9.791881, 1e-6);
  EXPECT_NEAR(earthRateNed(lat).x(), 6.425363e-5, 1e-10);
  EXPECT_NEAR(earthRateNed(lat).x() / nf::units::kDegPerHour, 13.2533, 1e-4);
  EXPECT_NEAR(normalGravity(0.0, 0.0), 9.7803253359, 1e-10);
  EXPECT_NEAR(normalGravity(0.0, 1000.0), 9.7803253359 - 3.086e-3, 1e-10);
}

TEST(Units, LabUnitFactorsAreTheExactOnes) {
  EXPECT_NEAR(nf::units::kDegPerHour, 4.84813681e-6, 1e-14);
  EXPECT_NEAR(nf::units::kDegPerRootHour, 2.90888209e-4, 1e-12);
  EXPECT_NEAR(nf::units::kDegPerHourPerRootHour, 8.08022802e-8, 1e-16);
  EXPECT_NEAR(nf::units::kMicroG, 9.80665e-6, 1e-15);
}

TEST(Rotation, EulerRoundTripAndElementwiseFormula) {
  const double yaw = 2.1, pitch = -0.3, roll = 0.7;
  const Eigen::Matrix3d c = dcmFromEuler(yaw, pitch, roll);
  EXPECT_NEAR(yawOf(c), yaw, 1e-14);
  EXPECT_NEAR(pitchOf(c), pitch, 1e-14);
  EXPECT_NEAR(rollOf(c), roll, 1e-14);
  // Element (1,2) of docs/theory.md §1.2 written out: cψ sθ sγ − sψ cγ.
  EXPECT_NEAR(c(0, 1), std::cos(yaw) * std::sin(pitch) * std::sin(roll) - std::sin(yaw) * std::cos(roll), 1e-15);
  EXPECT_NEAR(c(2, 0), -std::sin(pitch), 1e-15);
}

TEST(Rotation, RotationVectorQuaternionMatchesAngleAxisAndTinyAngleSeries) {
  const Eigen::Vector3d v(0.3, -0.2, 0.5);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix();
  EXPECT_LT((dcmFromRotationVector(v) - expected).norm(), 1e-14);
  const Eigen::Vector3d tiny(1e-10, -2e-10, 3e-10);
  const Eigen::Matrix3d small = dcmFromRotationVector(tiny);
  EXPECT_LT((small - (Eigen::Matrix3d::Identity() + skew(tiny))).norm(), 1e-19);
  EXPECT_LT((veeSkewPart(small) - tiny).norm(), 1e-19);
}

TEST(Rotation, SkewIsTheCrossProduct) {
  const Eigen::Vector3d a(1, 2, 3), b(-4, 0.5, 2);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
}

TEST(Rotation, WrapKeepsAnglesInRange) {
  EXPECT_NEAR(wrapPi(3 * nf::units::kPi / 2), -nf::units::kPi / 2, 1e-15);
  EXPECT_NEAR(wrapPi(-nf::units::kPi), nf::units::kPi, 1e-15);
  EXPECT_NEAR(wrapTwoPi(-0.5), 2 * nf::units::kPi - 0.5, 1e-15);
}

TEST(Algorithm, NamesRoundTripAndUnknownIsRefused) {
  for (Algorithm a : kAllAlgorithms) EXPECT_EQ(algorithmFromName(algorithmName(a)), a);
  EXPECT_FALSE(algorithmFromName("Fixed").has_value());
  EXPECT_EQ(algorithmNameList(), "fixed, two-position, continuous, continuous-ext");
}
