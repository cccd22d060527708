#include "nf/estimation/strapdown.h"
