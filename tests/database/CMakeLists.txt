nf_add_test(test_store.cpp LABELS unit DEPS nf::database SQLiteCpp)
nf_add_test(test_store_refusals.cpp LABELS unit DEPS nf::database SQLiteCpp)
nf_add_test(test_store_migration.cpp LABELS unit DEPS nf::database SQLiteCpp)
find_package(ZLIB REQUIRED)  # an independent CRC-32 to check ours against
nf_add_test(test_imu_recording.cpp LABELS unit DEPS nf::database SQLiteCpp ZLIB::ZLIB)
# Only the header-only protocol constants of hal/can (the LSBs a recording must not coarsen), not
# the library: the database layer does not depend on hal.
target_include_directories(test_imu_recording PRIVATE ${PROJECT_SOURCE_DIR}/hal/can/include)
nf_add_test(test_store_crash.cpp LABELS unit DEPS nf::database SQLiteCpp)
# Someone else's file: schema check, query guard, typed reads, special files, URI names, close.
nf_add_test(test_store_trust.cpp LABELS unit DEPS nf::database SQLiteCpp)
add_subdirectory(pg)
nf_add_test(test_store_timing.cpp LABELS unit DEPS nf::database SQLiteCpp)
# An older file: read through a migrated copy, the file byte-identical; migrated in place after a
# backup. The older versions are written by the library's own migrations (database/src/schema.h).
nf_add_test(test_store_older.cpp LABELS unit DEPS nf::database SQLiteCpp)
target_include_directories(test_store_older PRIVATE ${PROJECT_SOURCE_DIR}/database/src)
add_executable(older_schema_tool older_schema_tool.cpp)
target_link_libraries(older_schema_tool PRIVATE nf::database SQLiteCpp)
target_include_directories(older_schema_tool PRIVATE ${PROJECT_SOURCE_DIR}/database/src)
nf_setup_target(older_schema_tool)
add_test(NAME cli_db_older COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_db_older.sh)
set_tests_properties(cli_db_older PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "NFBENCH=$<TARGET_FILE:nfbench>;NF_OLDER_SCHEMA_TOOL=$<TARGET_FILE:older_schema_tool>;NF_DEMO_PLAN=${PROJECT_SOURCE_DIR}/examples/demo-campaign.json")
