// Placeholder: filled with the Modbus turntable work.
#include "commands.h"

namespace nf::app {
void addSimTurntableCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
