// The enum-name table helper (nf/core/enum_names.h) and the tables built on it: a name read
// back gives the value it was written from, and a name no table lists is refused.
#include <gtest/gtest.h>

#include <optional>
#include <string>
#include <string_view>

#include "nf/core/enum_names.h"
#include "nf/estimation/algorithm.h"
#include "nf/estimation/covariance_analysis.h"

namespace {

enum class Colour { kRed = 3, kGreen = 7, kBlue = -1, kUnlisted = 42 };

constexpr nf::EnumNames<Colour, 3> kColours = {
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}}};

TEST(EnumNames, NameOfGivesTheTableNameOrTheFallback) {
  EXPECT_EQ(nf::nameOf(kColours, Colour::kGreen), "green");
  EXPECT_EQ(nf::nameOf(kColours, Colour::kBlue), "blue");
  EXPECT_EQ(nf::nameOf(kColours, Colour::kUnlisted), "unknown");
  EXPECT_EQ(nf::nameOf(kColours, Colour::kUnlisted, "?"), "?");
  // Names are literals: data() is a C string for the const char* APIs.
  EXPECT_STREQ(nf::nameOf(kColours, Colour::kRed).data(), "red");
}

TEST(EnumNames, FromNameIsExact) {
  EXPECT_EQ(nf::fromName(kColours, "red"), std::optional<Colour>(Colour::kRed));
  EXPECT_EQ(nf::fromName(kColours, "blue"), std::optional<Colour>(Colour::kBlue));
  EXPECT_EQ(nf::fromName(kColours, "Red"), std::nullopt);
  EXPECT_EQ(nf::fromName(kColours, "red "), std::nullopt);
  EXPECT_EQ(nf::fromName(kColours, ""), std::nullopt);
  EXPECT_EQ(nf::fromName(kColours, "unknown"), std::nullopt);
}

TEST(EnumNames, NameListKeepsTableOrder) {
  EXPECT_EQ(nf::nameList(kColours), "red, green, blue");
  EXPECT_EQ(nf::nameList(kColours, "|"), "red|green|blue");
}

TEST(EnumNames, UniquenessCheckFindsRepeatedNamesAndValues) {
  static_assert(nf::namesAreUnique(kColours));
  constexpr nf::EnumNames<Colour, 2> kSameName = {{{Colour::kRed, "red"}, {Colour::kGreen, "red"}}};
  constexpr nf::EnumNames<Colour, 2> kSameValue = {{{Colour::kRed, "red"}, {Colour::kRed, "rouge"}}};
  static_assert(!nf::namesAreUnique(kSameName));
  static_assert(!nf::namesAreUnique(kSameValue));
  SUCCEED();
}

// The library's tables, through their unchanged public functions.
TEST(EnumNames, AlgorithmNamesRoundTrip) {
  for (nf::est::Algorithm a : nf::est::kAllAlgorithms) {
    const std::string_view name = nf::est::algorithmName(a);
    EXPECT_NE(name, "unknown");
    EXPECT_EQ(nf::est::algorithmFromName(name), std::optional<nf::est::Algorithm>(a)) << name;
  }
  EXPECT_EQ(nf::est::algorithmNameList(), "fixed, two-position, continuous, continuous-ext");
  EXPECT_EQ(nf::est::algorithmFromName("gyrocompass"), std::nullopt);
}

TEST(EnumNames, FilterVariantNames) {
  EXPECT_EQ(nf::est::filterVariantName(nf::est::FilterVariant::kFixed16), "fixed-16");
  EXPECT_EQ(nf::est::filterVariantName(nf::est::FilterVariant::kContinuousExtExact), "continuous-ext-exact");
  EXPECT_EQ(nf::est::filterVariantName(static_cast<nf::est::FilterVariant>(99)), "unknown");
}

}  // namespace
