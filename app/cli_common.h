#pragma once
// Helpers shared by the nfbench subcommands: parameter loading and one-line option errors.
#include <sstream>
#include <stdexcept>
#include <string>

#include "nf/bench/parameter_file.h"
#include "nf/estimation/parameters.h"

namespace nf::app {

/// The reference set, or the file's values when a path is given.
inline est::Parameters loadParamsOrReference(const std::string& path) {
  return path.empty() ? est::Parameters::reference() : bench::loadParameterFile(path);
}

/// Throws "--option = value is out of range [lo, hi]" unless lo <= value <= hi.
inline void requireRange(const std::string& option, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream s;
    s << option << " = " << value << " is out of range [" << lo << ", " << hi << "]";
    throw std::runtime_error(s.str());
  }
}

}  // namespace nf::app
