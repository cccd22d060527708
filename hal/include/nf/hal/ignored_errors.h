#pragma once
// Errors a caller has to swallow because it cannot report them (a destructor, a best-effort step
// of a teardown whose outcome is already decided). Each one is counted here, process-wide, so none
// is silent: diagnostics show the count and the last one. Thread-safe.
#include <cstdint>
#include <string>

namespace nf::hal {

void noteIgnoredError(const char* where, const std::string& what) noexcept;
std::uint64_t ignoredErrorCount();
/// "WHERE: WHAT" of the latest one, or empty.
std::string lastIgnoredError();

}  // namespace nf::hal
