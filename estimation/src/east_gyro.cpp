#include "nf/estimation/east_gyro.h"
