# The mathematics: Eigen only, no I/O, no Qt, no file formats.
nf_add_library(estimation
  SOURCES
    src/algorithm.cpp
    src/earth.cpp
    src/rotation.cpp
    src/parameters.cpp
    src/table_motion.cpp
    src/imu_simulator.cpp
    src/strapdown.cpp
    src/coarse_alignment.cpp
    src/error_budget.cpp
    src/error_state_model.cpp
    src/covariance_analysis.cpp
    src/alignment_filter.cpp
    src/statistics.cpp
    src/allan.cpp
    src/allan_fit.cpp
    src/allan_covariance.cpp
    src/allan_model.cpp
    src/allan_readings.cpp
    src/allan_despike.cpp
    src/gyro_record.cpp
    src/east_gyro.cpp
  DEPS nf::core Eigen3::Eigen)
