set(CMAKE_AUTOMOC ON)
add_subdirectory(plots)
