# Evaluation drivers: every eval/NAME.cc is one executable NAME, driven by scripts/eval/*.py.
# They may use tests/support (synthetic problems, real pairs cut from ../shared/data).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs features2d stitching)
file(GLOB PLUMB_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
foreach(source ${PLUMB_EVAL_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE plumb_test_support plumb_lib plumb_solvers ${OpenCV_LIBS})
endforeach()

# synthetic_study: the paper's synthetic study (scripts/eval/synthetic.py). The smoke runs fail
# unless noise-free errors are below 1e-6 and the 1 px medians within sane bounds.
find_package(CLI11 REQUIRED)
target_link_libraries(synthetic_study PRIVATE CLI11::CLI11)
add_test(NAME synthetic_study_smoke
         COMMAND synthetic_study --experiment noise --problems 50 --seed 1 --check)
add_test(NAME synthetic_study_distortion_smoke
         COMMAND synthetic_study --experiment distortion --problems 50 --seed 1 --check)
add_test(NAME synthetic_script_smoke
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/eval/synthetic.py
                 --build ${CMAKE_BINARY_DIR} --problems 30 --out ${CMAKE_BINARY_DIR}/synthetic_smoke
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(synthetic_study_smoke synthetic_study_distortion_smoke synthetic_script_smoke
                     PROPERTIES TIMEOUT 60)
set_tests_properties(synthetic_study_smoke synthetic_study_distortion_smoke synthetic_script_smoke
                     PROPERTIES LABELS slow)

# pairs_table: the paper's real-data Table 2 and Fig. 4 (scripts/eval/pairs.py). The quick run
# fails when H1f(G) on undistorted pairs misses sane bounds (median error 1 px, focal 1 %,
# failures 20 %).
target_link_libraries(pairs_table PRIVATE CLI11::CLI11)
add_test(NAME pairs_script_quick
         COMMAND /usr/bin/python3 scripts/eval/pairs.py --quick --build ${CMAKE_BINARY_DIR}
                 --out ${CMAKE_BINARY_DIR}/pairs_quick
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(pairs_script_quick PROPERTIES TIMEOUT 600 LABELS slow)

# End-to-end comparison with OpenCV and Hugin on one small set (scripts/eval/run.sh --quick): fails
# when a tool did not run or plumb's scores leave their bounds; Hugin's cpfind dominates the time.
target_link_libraries(opencv_stitch PRIVATE CLI11::CLI11)
add_test(NAME eval_quick
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/eval/run.sh --quick --build ${CMAKE_BINARY_DIR}
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(eval_quick PROPERTIES TIMEOUT 1800 LABELS "eval;slow")
