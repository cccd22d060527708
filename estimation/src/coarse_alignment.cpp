#include "nf/estimation/coarse_alignment.h"
