# CAN IMU: protocol constants, codec, frame I/O over SocketCAN / any fd / SLCAN / candump logs, the
# ImuSource over them, and the simulated IMU that emits the frames.
nf_add_library(hal_can
  SOURCES src/placeholder.cpp
  DEPS nf::hal nf::hal_sim
  PRIVATE_DEPS Threads::Threads)
