// The native receiver's suite (test_can_assembler.cpp) against the native IMU profile's
// ProfileDecoder: one decoding path must count every fault as the native one does.
#define AssemblerTest NativeProfileAssemblerTest
#include "test_can_assembler.cpp"  // NOLINT(bugprone-suspicious-include): the same suite, renamed above
