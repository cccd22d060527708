# The one redaction of connection strings, checked against libpq's parser (no server).
nf_add_test(test_conninfo.cpp LABELS unit DEPS nf::db_pg PkgConfig::PQXX)

# The lab store against a real PostgreSQL server (pg_server.h starts one; skipped with the reason
# when Debian's postgresql is not installed).
nf_add_test(test_lab_store.cpp LABELS integration DEPS nf::db_pg nf::bench nf::database PkgConfig::PQXX TIMEOUT 600)
add_dependencies(test_lab_store nfbench)
target_compile_definitions(test_lab_store PRIVATE NF_NFBENCH="$<TARGET_FILE:nfbench>"
                                                  NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Four bench processes running and publishing at once: minutes (label slow).
nf_add_test(test_lab_store_load.cpp LABELS slow DEPS nf::database PkgConfig::PQXX nlohmann_json::nlohmann_json
            TIMEOUT 1800)
add_dependencies(test_lab_store_load nfbench)
target_compile_definitions(test_lab_store_load PRIVATE NF_NFBENCH="$<TARGET_FILE:nfbench>"
                                                       NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The plan's publish_to: nfbench run publishing in the background, with the server up and down.
nf_add_test(test_lab_publish_to.cpp LABELS integration DEPS nf::database nf::db_pg PkgConfig::PQXX nlohmann_json::nlohmann_json
            TIMEOUT 600)
add_dependencies(test_lab_publish_to nfbench)
target_compile_definitions(test_lab_publish_to PRIVATE NF_NFBENCH="$<TARGET_FILE:nfbench>"
                                                       NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Several units on one table: a 4-unit simulated campaign into the bench's file and the lab store.
nf_add_test(test_lab_units.cpp LABELS integration DEPS nf::database PkgConfig::PQXX nlohmann_json::nlohmann_json
            TIMEOUT 600)
add_dependencies(test_lab_units nfbench)
target_compile_definitions(test_lab_units PRIVATE NF_NFBENCH="$<TARGET_FILE:nfbench>"
                                                  NF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
