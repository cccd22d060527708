#include "nf/estimation/covariance_analysis.h"
