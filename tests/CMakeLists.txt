include(GoogleTest)
add_subdirectory(estimation)
add_subdirectory(input)
add_subdirectory(hal)
add_subdirectory(database)
add_subdirectory(bench)
add_subdirectory(app)
if(NF_BUILD_GUI)
  add_subdirectory(ui)
endif()
add_subdirectory(fuzz)
add_subdirectory(hostile)
add_subdirectory(package)

# Every document the tree cites is in the tree (docs/contributing.md §8).
add_test(NAME doc_refs COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-doc-refs.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(doc_refs PROPERTIES LABELS unit)
# ...and that check fails on a page missing from docs/README.md or a reference to no page.
add_test(NAME doc_refs_index COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_refs_index.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(doc_refs_index PROPERTIES LABELS unit)

# One target per label that builds exactly the executables of its tests (the sanitizer builds of
# .ci/run build these instead of the whole tree).
foreach(label unit gui threaded)
  get_property(targets GLOBAL PROPERTY NF_TESTS_${label})
  add_custom_target(tests_${label})
  if(targets)
    add_dependencies(tests_${label} ${targets})
  endif()
endforeach()
