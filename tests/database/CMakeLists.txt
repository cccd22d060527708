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
