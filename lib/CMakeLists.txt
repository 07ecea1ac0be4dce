# Pipeline stages: io, features, matching, robust, alignment, compose, report, pipeline. Three
# libraries, so that what links only the first stages (the fuzzers, the unit tests of io and
# features) does not compile the rest:
#   plumb_io        image and sidecar I/O, metadata, the camera model, the version
#   plumb_features  feature detection and matching
#   plumb_lib       everything else: estimation, alignment, compositing, reports, the pipeline
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc features2d flann)
find_package(OpenImageIO REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Ceres REQUIRED)
find_package(Threads REQUIRED)

file(GLOB PLUMB_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/io/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/camera/*.cc)
add_library(plumb_io STATIC ${PLUMB_IO_SOURCES} version.cc)
target_include_directories(plumb_io PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(plumb_io PUBLIC PLUMB_VERSION="${PROJECT_VERSION}")
target_link_libraries(plumb_io
  PUBLIC plumb_geometry Eigen3::Eigen opencv_core opencv_imgproc OpenImageIO::OpenImageIO
         nlohmann_json::nlohmann_json)

file(GLOB PLUMB_FEATURES_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/features/*.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/matching/*.cc)
add_library(plumb_features STATIC ${PLUMB_FEATURES_SOURCES})
target_link_libraries(plumb_features
  PUBLIC plumb_io opencv_features2d opencv_flann Threads::Threads)

file(GLOB_RECURSE PLUMB_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM PLUMB_LIB_SOURCES ${PLUMB_IO_SOURCES} ${PLUMB_FEATURES_SOURCES}
     ${CMAKE_CURRENT_SOURCE_DIR}/version.cc)
add_library(plumb_lib STATIC ${PLUMB_LIB_SOURCES})
target_link_libraries(plumb_lib
  PUBLIC plumb_features plumb_io plumb_solvers plumb_blend Ceres::ceres Threads::Threads)
# Most of plumb_lib's sources parse Eigen and OpenCV's core before their own code: parse them once
# (GCC only, as for the tests in tests/CMakeLists.txt). It shortens CI's Release build.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_precompile_headers(plumb_lib PRIVATE <Eigen/Dense> <opencv2/core.hpp> <algorithm> <cmath>
                            <string> <vector>)
endif()
