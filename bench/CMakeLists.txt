# Campaigns, procedures and file formats: everything that turns estimation/ into a bench.
nf_add_library(bench
  SOURCES
    src/parameter_file.cpp
    src/imu_file.cpp
    src/rate_file.cpp
    src/allan_analysis.cpp
    src/campaign_plan.cpp
    src/plan_file.cpp
    src/plan_fields.cpp
    src/plan_rules.cpp
    src/plan_units.cpp
    src/plan_trials.cpp
    src/report.cpp
    src/output_text.cpp
    src/report_svg.cpp
    src/table_angle_tracker.cpp
    src/imu_clock.cpp
    src/steady_rotation_fit.cpp
    src/poll_latency.cpp
    src/trial_timing.cpp
    src/trial_procedure.cpp
    src/shared_table.cpp
    src/stop_cause.cpp
    src/alignment_pipeline.cpp
    src/campaign_runner.cpp
    src/campaign_runner_units.cpp
    src/campaign_start.cpp
    src/trial_prediction.cpp
    src/run_publishing.cpp
    src/resumable_campaigns.cpp
    src/trial_record.cpp
    src/campaign_results.cpp
    src/campaign_report.cpp
    src/lab_report.cpp
    src/campaign_design.cpp
    src/heading_prior.cpp
    src/lab_link.cpp
    src/turntable_lock.cpp
  DEPS nf::core nf::estimation nf::input nf::hal nf::database nlohmann_json::nlohmann_json)

# The PostgreSQL lab store behind bench's LabLink (nf/bench/lab_link.h): its own target so that
# nf::bench, and everything that only reads plans, links no libpqxx or libpq. The programs link it
# and call setLabLink(postgresLabLink()).
nf_add_library(bench_lab
  SOURCES src/lab_link_pg.cpp
  DEPS nf::bench
  PRIVATE_DEPS nf::db_pg)

# The device factory (every turntable, IMU and simulated rig of the bench is built there), the
# campaign's device sessions on it and the campaign session that opens them: a separate target so
# the rest of bench/ builds and tests without the device drivers. The drivers and simulators are
# private: a user of the factory (the GUI) does not even get their include paths, so including a
# driver header there fails to build.
nf_add_library(bench_devices
  SOURCES src/device_factory.cpp src/simulated_rig.cpp src/unit_bus_check.cpp src/unit_buses.cpp src/device_session.cpp src/campaign_session.cpp src/operator_message.cpp
  DEPS nf::bench
  PRIVATE_DEPS nf::hal_modbus_sim nf::hal_can_sim)

# The build's version and file locations (cmake/NfBuildInfo.cmake): its own target, so a new commit
# recompiles one file and relinks only the programs that show the version.
nf_add_library(build_info SOURCES src/build_info.cpp)
target_include_directories(nf_build_info PRIVATE ${NF_GENERATED_DIR})
