cmake_minimum_required(VERSION 3.22)
project(plumb VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra)

option(PLUMB_BUILD_TESTS "Build the tests and benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

add_subdirectory(solvers)
add_subdirectory(blend)
add_subdirectory(lib)
add_subdirectory(app)

if(PLUMB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(eval)
endif()
