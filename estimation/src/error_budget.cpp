#include "nf/estimation/error_budget.h"
