# nf::db_pg: publish a bench's SQLite file to the lab's PostgreSQL store and read it back as a
# report source (docs/lab-store.md). Debian's libpqxx has no CMake config, and its pkg-config file
# does not name libpq: both by pkg-config.
pkg_check_modules(PQXX REQUIRED IMPORTED_TARGET GLOBAL libpqxx>=6.4 libpq)
nf_add_library(db_pg
  SOURCES src/conninfo.cpp src/lab_common.cpp src/lab_schema.cpp src/lab_publish.cpp src/lab_reader.cpp src/background_publisher.cpp
  DEPS nf::database
  PRIVATE_DEPS PkgConfig::PQXX Threads::Threads nlohmann_json::nlohmann_json)
