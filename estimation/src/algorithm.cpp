#include "nf/estimation/algorithm.h"

#include "nf/core/enum_names.h"

namespace nf::est {

namespace {

constexpr EnumNames<Algorithm, 4> kAlgorithmNames = {{{Algorithm::kFixed, "fixed"},
                                                      {Algorithm::kTwoPosition, "two-position"},
                                                      {Algorithm::kContinuous, "continuous"},
                                                      {Algorithm::kContinuousExt, "continuous-ext"}}};
static_assert(namesAreUnique(kAlgorithmNames));

}  // namespace

std::string_view algorithmName(Algorithm algorithm) {
  return nameOf(kAlgorithmNames, algorithm);
}

std::optional<Algorithm> algorithmFromName(std::string_view name) {
  return fromName(kAlgorithmNames, name);
}

std::string algorithmNameList() {
  return nameList(kAlgorithmNames);
}

}  // namespace nf::est
