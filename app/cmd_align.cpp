// placeholder: being written
#include "commands.h"

namespace nf::app {
void addAlignCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
