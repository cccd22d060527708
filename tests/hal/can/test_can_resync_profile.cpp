// The native receiver's resynchronisation suite (test_can_resync.cpp) against the native IMU
// profile's ProfileDecoder: joining mid-stream, IMU restarts, bus-off and the counter wraps must
// number and count as the native receiver does.
#define ResyncTest NativeProfileResyncTest
#define ResyncThroughALog NativeProfileResyncThroughALog
#include "test_can_resync.cpp"  // NOLINT(bugprone-suspicious-include): the same suites, renamed above
