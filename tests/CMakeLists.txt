find_package(GTest REQUIRED)
include(GoogleTest)

# Shared helpers for tests and benchmarks (synthetic problems, allocation counting).
file(GLOB PLUMB_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(plumb_test_support STATIC ${PLUMB_TEST_SUPPORT_SOURCES})
target_link_libraries(plumb_test_support PUBLIC plumb_lib plumb_solvers GTest::gtest)

# Test binaries labelled `fast`: the unit tests of the parsers, reports, root finders, matching and
# alignment, what CI runs again in the sanitizer build (scripts/test.sh; its build and run must fit
# CI's budget). Every other one is `slow`. The target plumb_fast_tests builds just the fast ones.
set(PLUMB_FAST_TEST_DIRS lib/io lib/report lib/matching lib/features lib/alignment solvers/poly)

# Every tests/**/NAME_test.cc is one test binary NAME_test, run from the project root so that
# tests can read ../shared/data.
file(GLOB_RECURSE PLUMB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
add_custom_target(plumb_fast_tests)
foreach(source ${PLUMB_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE plumb_test_support GTest::gtest GTest::gtest_main)
  file(RELATIVE_PATH relative ${CMAKE_CURRENT_SOURCE_DIR} ${source})
  get_filename_component(folder ${relative} DIRECTORY)
  if(folder IN_LIST PLUMB_FAST_TEST_DIRS)
    set(label fast)
    add_dependencies(plumb_fast_tests ${name})
  else()
    set(label slow)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120
                       PROPERTIES LABELS ${label})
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
