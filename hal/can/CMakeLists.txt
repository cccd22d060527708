# CAN IMU: protocol constants, codec, frame I/O over SocketCAN / any fd / SLCAN / candump logs, the
# ImuSource over them, and the simulated IMU that emits the frames (docs/can-imu-protocol.md).
nf_add_library(hal_can
  SOURCES src/codec.cpp src/frame_io.cpp src/slcan.cpp src/candump.cpp src/can_imu_source.cpp src/sim_imu.cpp
  DEPS nf::hal nf::hal_sim
  PRIVATE_DEPS Threads::Threads)
