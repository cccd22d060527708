# The DBC reader (docs/dbc.md): stands alone so that a DBC-driven IMU profile, a test tool or a
# fuzz target links only it; nf::input gives it the file guard every operator file goes through.
nf_add_library(can_dbc
  SOURCES src/dbc.cpp src/dbc_checks.cpp src/dbc_signal.cpp
  PRIVATE_DEPS nf::input)
# CAN IMU: protocol constants, codec, frame I/O over SocketCAN / any fd / SLCAN / candump logs and
# the ImuSource over them (docs/can-imu-protocol.md), and the profile-driven codec for any other
# IMU (docs/imu-profiles.md). The simulated IMU that emits the frames is its own target, so the
# driver links no simulator.
nf_add_library(hal_can
  SOURCES src/codec.cpp src/frame_io.cpp src/slcan.cpp src/candump.cpp src/can_imu_source.cpp
    src/imu_profile.cpp src/profile_codec.cpp src/sample_numbering.cpp
  DEPS nf::hal nf::can_dbc
  PRIVATE_DEPS Threads::Threads nf::input nlohmann_json::nlohmann_json)
nf_add_library(hal_can_sim
  SOURCES src/sim_imu.cpp
  DEPS nf::hal_can nf::hal_sim
  PRIVATE_DEPS Threads::Threads)
