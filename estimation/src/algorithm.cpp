#include "nf/estimation/algorithm.h"

namespace nf::est {

std::string_view algorithmName(Algorithm algorithm) {
  switch (algorithm) {
    case Algorithm::kFixed:
      return "fixed";
    case Algorithm::kTwoPosition:
      return "two-position";
    case Algorithm::kContinuous:
      return "continuous";
    case Algorithm::kContinuousExt:
      return "continuous-ext";
  }
  return "unknown";
}

std::optional<Algorithm> algorithmFromName(std::string_view name) {
  for (Algorithm a : kAllAlgorithms) {
    if (algorithmName(a) == name) return a;
  }
  return std::nullopt;
}

std::string algorithmNameList() {
  std::string out;
  for (Algorithm a : kAllAlgorithms) {
    if (!out.empty()) out += ", ";
    out += algorithmName(a);
  }
  return out;
}

}  // namespace nf::est
