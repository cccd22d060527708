// The one table of rate units (nf/core/units.h): each factor against the unit's definition
// computed here from π and the hour, and only the listed spellings accepted.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "nf/core/units.h"

namespace {

TEST(RateUnits, EachFactorIsTheUnitsDefinition) {
  const double pi = std::acos(-1.0);
  // Relative 1e-15: a couple of ulps between the header's literal π and acos(-1).
  EXPECT_NEAR(*nf::units::rateUnitToSi("deg/h") / (pi / 180.0 / 3600.0), 1.0, 1e-15);
  EXPECT_NEAR(*nf::units::rateUnitToSi("deg/s") / (pi / 180.0), 1.0, 1e-15);
  EXPECT_EQ(*nf::units::rateUnitToSi("rad/s"), 1.0);
}

TEST(RateUnits, OtherSpellingsAreRefusedAndTheListNamesTheAcceptedOnes) {
  for (const char* bad : {"", "DEG/H", "deg/hr", "dph", "rad/s ", "deg"})
    EXPECT_EQ(nf::units::rateUnitToSi(bad), std::nullopt) << bad;
  EXPECT_EQ(nf::units::rateUnitNames(), "deg/h, deg/s, rad/s");
}

}  // namespace
