# Gravity frames and polynomial root finders: what the solvers build on, and all that image I/O
# needs of this directory (lib/io reads gravity; the sanitizer build compiles no solver for it).
file(GLOB PLUMB_ROOT_FINDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/poly/*.cc)
add_library(plumb_geometry STATIC gravity.cc ${PLUMB_ROOT_FINDER_SOURCES})
target_include_directories(plumb_geometry PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plumb_geometry PUBLIC Eigen3::Eigen)

# Minimal solvers: Eigen only, pure functions.
file(GLOB PLUMB_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM PLUMB_SOLVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/gravity.cc)
add_library(plumb_solvers STATIC ${PLUMB_SOLVER_SOURCES})
target_link_libraries(plumb_solvers PUBLIC plumb_geometry)
# The solvers and their root finders are the hot path of robust estimation: let the compiler use
# the host's vector unit only when asked, so binaries stay portable by default.
option(PLUMB_NATIVE "Compile with -march=native" OFF)
if(PLUMB_NATIVE)
  target_compile_options(plumb_geometry PRIVATE -march=native)
  target_compile_options(plumb_solvers PRIVATE -march=native)
endif()
