// Placeholder: filled with the Modbus turntable work.
#include "commands.h"

namespace nf::app {
void addTurntableCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
