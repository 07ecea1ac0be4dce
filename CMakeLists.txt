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
option(PLUMB_SANITIZE "Instrument every plumb target with AddressSanitizer and UBSan" OFF)
option(PLUMB_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; implies PLUMB_SANITIZE)" OFF)

# One clang build serves both the sanitized tests and the fuzzers (scripts/test.sh). System
# libraries (OpenCV, OIIO, Ceres, libstdc++) stay uninstrumented: ASan still sees their heap.
if(PLUMB_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PLUMB_FUZZ needs clang for libFuzzer: -DCMAKE_CXX_COMPILER=clang++-14")
  endif()
  set(PLUMB_SANITIZE ON)
endif()
if(PLUMB_SANITIZE)
  set(PLUMB_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined
                            -fno-omit-frame-pointer)
  add_compile_options(${PLUMB_SANITIZER_FLAGS})
  add_link_options(${PLUMB_SANITIZER_FLAGS})
  # libstdc++'s bounds checks: an index past a string_view's or vector's size within their
  # allocation is invisible to ASan.
  add_compile_definitions(_GLIBCXX_ASSERTIONS)
endif()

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
if(PLUMB_FUZZ)
  enable_testing()
  add_subdirectory(fuzz)
endif()
