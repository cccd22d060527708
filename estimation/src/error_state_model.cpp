#include "nf/estimation/error_state_model.h"
