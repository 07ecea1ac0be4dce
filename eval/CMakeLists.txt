# Evaluation drivers: every eval/NAME.cc is one executable NAME, driven by scripts/eval/*.py.
# They may use tests/support (synthetic problems, real pairs cut from ../shared/data).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d stitching)
file(GLOB PLUMB_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${PLUMB_EVAL_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE plumb_test_support plumb_lib plumb_solvers ${OpenCV_LIBS})
endforeach()
