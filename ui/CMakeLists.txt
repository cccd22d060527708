set(CMAKE_AUTOMOC ON)
# The desktop app's library: the bench worker thread, the main window and its panels.
add_subdirectory(plots)
nf_add_library(ui
  SOURCES
    include/nf/ui/bench_worker.h
    src/bench_worker.cpp
    include/nf/ui/detail_message.h
    src/detail_message.cpp
    include/nf/ui/turntable_controller.h
    src/turntable_controller.cpp
    include/nf/ui/imu_monitor.h
    src/imu_monitor.cpp
    include/nf/ui/hardware_panel.h
    src/hardware_panel.cpp
    src/hardware_panel_imu.cpp
    src/hardware_panel_campaign.cpp
    include/nf/ui/campaign_panel.h
    src/campaign_panel.cpp src/campaign_panel_run.cpp src/trial_queue_model.cpp
    include/nf/ui/live_panel.h
    src/live_panel.cpp
    include/nf/ui/event_log_panel.h
    src/event_log_panel.cpp
    include/nf/ui/unit_dialog.h
    src/unit_dialog.cpp
    include/nf/ui/publish_dialog.h
    src/publish_dialog.cpp
    include/nf/ui/main_window.h
    src/main_window.cpp
    src/main_window_run.cpp
  # No hal/can: a profile's name and rate come from the device factory (bench/device_factory.h),
  # so including a CAN header here fails to build.
  DEPS nf::core nf::ui_plots nf::bench nf::bench_devices nf::database nf::db_pg Qt5::Widgets Qt5::Concurrent Qwt::Qwt
  PRIVATE_DEPS nf::build_info)
