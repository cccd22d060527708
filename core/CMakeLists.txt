# The utilities every layer uses: the lab-unit factors (units.h), the enum name tables
# (enum_names.h) and {fmt}. Header-only, no Eigen and no I/O, so a layer gets them without
# depending on the mathematics.
add_library(nf_core INTERFACE)
add_library(nf::core ALIAS nf_core)
target_include_directories(nf_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(nf_core INTERFACE fmt::fmt)
