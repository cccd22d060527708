#include "nf/estimation/allan_fit.h"
