// placeholder: being written
#include "commands.h"

namespace nf::app {
void addSimulateImuCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
