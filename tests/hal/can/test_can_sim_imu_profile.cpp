// The simulated IMU suite (test_can_sim_imu.cpp) with CanImuSource reading through the native IMU
// profile's ProfileDecoder instead of the native receiver.
#define SimImuOverSocketpair NativeProfileOverSocketpair
#define SimImuFaults NativeProfileFaults
#define CanImuSourceReplay NativeProfileReplay
#define CanImuSourceSlcan NativeProfileSlcan
#include "test_can_sim_imu.cpp"  // NOLINT(bugprone-suspicious-include): the same suites, renamed above
