find_package(GTest REQUIRED)
include(GoogleTest)

# Shared helpers for tests and benchmarks (synthetic problems, allocation counting).
file(GLOB PLUMB_TEST_SUPPORT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cc)
add_library(plumb_test_support STATIC ${PLUMB_TEST_SUPPORT_SOURCES})
target_link_libraries(plumb_test_support PUBLIC plumb_lib plumb_solvers GTest::gtest)

# Every tests/**/NAME_test.cc is one test binary NAME_test, run from the project root so that
# tests can read ../shared/data.
file(GLOB_RECURSE PLUMB_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(source ${PLUMB_TEST_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE plumb_test_support GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 120)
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
