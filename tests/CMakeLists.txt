include(GoogleTest)
add_subdirectory(estimation)
add_subdirectory(bench)
add_subdirectory(app)
