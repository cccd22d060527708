#include "nf/bench/imu_file.h"
