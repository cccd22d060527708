#include "nf/hal/sim/sim_world.h"
