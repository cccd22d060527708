# SQLite store (docs/database.md): schema, migrations, repositories. No Qt.
nf_add_library(database
  SOURCES src/store.cpp src/store_campaigns.cpp src/store_trials.cpp src/store_results.cpp src/store_events.cpp
          src/store_locks.cpp src/schema.cpp src/imu_recording.cpp
  DEPS nf::core nf::estimation
  PRIVATE_DEPS nf::input SQLiteCpp nlohmann_json::nlohmann_json)

# The lab store (docs/lab-store.md): PostgreSQL through Debian's libpqxx and libpq. No Qt.
add_subdirectory(pg)
