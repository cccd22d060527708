#include "nf/estimation/imu_simulator.h"
