find_package(GTest REQUIRED)

# Shared helpers for tests and benchmarks. plumb_test_base needs only plumb_io (files, images,
# processes, reference roots, allocation counting); plumb_test_support adds the synthetic
# problems, scenes and real pairs built with the whole pipeline.
set(PLUMB_TEST_BASE_SOURCES
    support/allocation_counter.cc support/images.cc support/polynomial_roots.cc
    support/run_command.cc support/small_disk.cc support/temp_dir.cc)
list(TRANSFORM PLUMB_TEST_BASE_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
add_library(plumb_test_base STATIC ${PLUMB_TEST_BASE_SOURCES})
target_link_libraries(plumb_test_base PUBLIC plumb_io GTest::gtest)

# In Release the tests' own code is compiled at -O1: it checks rather than computes, and at -O3
# compiling it took a fifth of CI's Release build; the libraries under test, the support libraries and the
# benchmarks keep the build type's flags. The headers nearly every test includes are precompiled
# once, in plumb_test_base (GCC only: clang refuses a header precompiled under other macro
# definitions, and the sanitizer build is clang's).
set(PLUMB_TEST_OPTIMISATION $<$<CONFIG:Release>:-O1>)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set(PLUMB_TEST_PCH ON)
  target_compile_options(plumb_test_base PRIVATE ${PLUMB_TEST_OPTIMISATION})
  target_precompile_headers(plumb_test_base PRIVATE <gtest/gtest.h> <Eigen/Dense>
                            <opencv2/core.hpp> <filesystem> <random> <string> <vector>)
endif()
file(GLOB PLUMB_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
list(REMOVE_ITEM PLUMB_TEST_SUPPORT_SOURCES ${PLUMB_TEST_BASE_SOURCES})
add_library(plumb_test_support STATIC ${PLUMB_TEST_SUPPORT_SOURCES})
target_link_libraries(plumb_test_support PUBLIC plumb_test_base plumb_lib plumb_solvers)

# Test binaries labelled `fast`: the unit tests of the parsers and image I/O, feature detection and
# the root finders, what CI runs again in the sanitizer build (scripts/test.sh). They link only
# plumb_features and plumb_test_base, so that build compiles no more than they need and fits CI's
# budget. Every other one is `slow`. The target plumb_fast_tests builds just the fast ones.
set(PLUMB_FAST_TEST_DIRS lib/io lib/features solvers/poly)

# Every tests/**/NAME_test.cc is one test binary NAME_test and one ctest test, run from the project
# root so that tests can read ../shared/data. One process per binary, not per gtest case: a binary
# that links OpenImageIO loads some 270 shared libraries and takes 0.25 s to start (0.45 s
# sanitized), which over 500 cases cost CI about 100 s. gtest names the failing cases.
file(GLOB_RECURSE PLUMB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_custom_target(plumb_fast_tests)
foreach(source ${PLUMB_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${PLUMB_TEST_OPTIMISATION})
  if(PLUMB_TEST_PCH)
    target_precompile_headers(${name} REUSE_FROM plumb_test_base)
  endif()
  file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR} ${source})
  get_filename_component(folder ${relative} DIRECTORY)
  if(folder IN_LIST PLUMB_FAST_TEST_DIRS)
    target_link_libraries(${name} PRIVATE plumb_test_base plumb_features GTest::gtest_main)
    set(label fast)
    add_dependencies(plumb_fast_tests ${name})
  else()
    target_link_libraries(${name} PRIVATE plumb_test_support GTest::gtest GTest::gtest_main)
    set(label slow)
  endif()
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS ${label})
endforeach()

# The tests under tests/app run the built plumb binary (and scripts with it).
foreach(source ${PLUMB_TEST_SOURCES})
  if(source MATCHES "/tests/app/")
    get_filename_component(name ${source} NAME_WE)
    target_compile_definitions(${name} PRIVATE PLUMB_EXECUTABLE="$<TARGET_FILE:plumb>")
    add_dependencies(${name} plumb)
  endif()
endforeach()

add_subdirectory(bench)
