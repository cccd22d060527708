// placeholder: being written
#include "commands.h"

namespace nf::app {
void addCovarianceCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
