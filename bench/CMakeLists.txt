# Campaigns, procedures and file formats: everything that turns estimation/ into a bench.
nf_add_library(bench
  SOURCES
    src/parameter_file.cpp
    src/imu_file.cpp
    src/rate_file.cpp
    src/campaign_plan.cpp
    src/report.cpp
    src/table_angle_tracker.cpp
    src/trial_procedure.cpp
  DEPS nf::estimation nf::hal nlohmann_json::nlohmann_json)
