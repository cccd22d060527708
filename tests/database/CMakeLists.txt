nf_add_test(test_store.cpp LABELS unit DEPS nf::database SQLiteCpp)
nf_add_test(test_store_refusals.cpp LABELS unit DEPS nf::database SQLiteCpp)
nf_add_test(test_store_migration.cpp LABELS unit DEPS nf::database SQLiteCpp)
find_package(ZLIB REQUIRED)  # an independent CRC-32 to check ours against
nf_add_test(test_imu_recording.cpp LABELS unit DEPS nf::database SQLiteCpp ZLIB::ZLIB)
nf_add_test(test_store_crash.cpp LABELS unit DEPS nf::database SQLiteCpp)
