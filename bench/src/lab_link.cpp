#include "nf/bench/lab_link.h"

#include <utility>

namespace nf::bench {
namespace {

// Set once by main() before any thread starts, read afterwards: no lock needed.
std::shared_ptr<const LabLink>& current() {
  static std::shared_ptr<const LabLink> link;
  return link;
}

}  // namespace

void setLabLink(std::shared_ptr<const LabLink> link) {
  current() = std::move(link);
}

const LabLink* labLink() {
  return current().get();
}

}  // namespace nf::bench
