# The install tree and the one version (docs/install.md). Real processes: label integration.
# The install tree's checks include the desktop app's.
if(TARGET nfbench-gui)
  add_test(NAME package_install_tree COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_tree.sh)
  set_tests_properties(package_install_tree PROPERTIES LABELS "integration;gui" TIMEOUT 300 SKIP_RETURN_CODE 77
                       ENVIRONMENT "NFBENCH=$<TARGET_FILE:nfbench>;NF_BUILD_DIR=${PROJECT_BINARY_DIR};NF_EXAMPLES_DIR=${NF_EXAMPLES_DIR}")
endif()
set(nf_version_env "NFBENCH=$<TARGET_FILE:nfbench>;NF_PROJECT_VERSION=${PROJECT_VERSION};NF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(TARGET nfbench-gui)
  string(APPEND nf_version_env ";NFBENCH_GUI=$<TARGET_FILE:nfbench-gui>")
endif()
add_test(NAME package_version COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/version.sh)
set_tests_properties(package_version PROPERTIES LABELS integration TIMEOUT 300 ENVIRONMENT "${nf_version_env}")
