#include "nf/estimation/alignment_filter.h"
