// placeholder: being written
#include "commands.h"

namespace nf::app {
void addBudgetCommand(CLI::App& app) { (void)app; }
}  // namespace nf::app
