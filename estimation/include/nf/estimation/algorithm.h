#pragma once
// The four fine-alignment algorithms, and the names used everywhere (CLI, files, database).
#include <array>
#include <optional>
#include <string>
#include <string_view>

namespace nf::est {

enum class Algorithm {
  kFixed,          ///< fixed position, 5-state filter [P50]
  kTwoPosition,    ///< 180° flip at T1, 16 states
  kContinuous,     ///< continuous rotation, 16 states, zero-velocity updates only
  kContinuousExt,  ///< continuous rotation + per-turn gyro-integral observation (docs/theory.md §6), 16 states
};

inline constexpr std::array<Algorithm, 4> kAllAlgorithms = {Algorithm::kFixed, Algorithm::kTwoPosition,
                                                            Algorithm::kContinuous, Algorithm::kContinuousExt};

std::string_view algorithmName(Algorithm algorithm);
std::optional<Algorithm> algorithmFromName(std::string_view name);
/// "fixed, two-position, continuous, continuous-ext" — for error messages.
std::string algorithmNameList();

}  // namespace nf::est
