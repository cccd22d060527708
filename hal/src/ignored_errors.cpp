#include "nf/hal/ignored_errors.h"

#include <atomic>
#include <mutex>

namespace nf::hal {
namespace {

std::atomic<std::uint64_t> g_count{0};
std::mutex g_mutex;
std::string g_last;  // guarded by g_mutex

}  // namespace

void noteIgnoredError(const char* where, const std::string& what) noexcept {
  g_count.fetch_add(1);
  try {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_last = std::string(where) + ": " + what;
  } catch (...) {
    // Out of memory for the message: the count above is kept.
  }
}

std::uint64_t ignoredErrorCount() {
  return g_count.load();
}

std::string lastIgnoredError() {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_last;
}

}  // namespace nf::hal
