#include "nf/estimation/allan.h"
