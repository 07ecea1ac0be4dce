# libFuzzer targets (PLUMB_FUZZ, clang): every fuzz/NAME_fuzz.cc is one executable NAME_fuzz, run by
# ctest (label `fuzz`) for a bounded time on its seed corpus.
file(GLOB PLUMB_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)

# Coverage feedback from the code under fuzz: lib/io, compiled into plumb_io. Only there, so that
# the sanitized tests linking plumb_io do not pay for comparison tracing everywhere (the ASan
# runtime provides the coverage callbacks in binaries without libFuzzer).
file(GLOB PLUMB_FUZZED_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/io/*.cc)
set_source_files_properties(${PLUMB_FUZZED_SOURCES} DIRECTORY ${PROJECT_SOURCE_DIR}/lib
                            PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)

# Generated seeds (fuzz_seeds.cc) in the build dir, written by the ctest fixture fuzz_seeds.
set(PLUMB_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
add_executable(plumb_fuzz_seeds fuzz_seeds.cc)
target_link_libraries(plumb_fuzz_seeds PRIVATE plumb_io)
add_test(NAME fuzz_seeds COMMAND plumb_fuzz_seeds ${PLUMB_FUZZ_SEEDS})
set_tests_properties(fuzz_seeds PROPERTIES FIXTURES_SETUP plumb_fuzz_seeds LABELS fuzz)

# Seeds from the project's sample set and ../shared/data/metadata, read in place (libFuzzer reads
# every extra corpus directory, only the first one is written to): a link per file keeps the
# exiftool listings and licences out.
set(PLUMB_SHARED_METADATA ${PROJECT_SOURCE_DIR}/../shared/data/metadata)
set(PLUMB_FUZZ_LINKS ${CMAKE_CURRENT_BINARY_DIR}/shared_seeds)
file(REMOVE_RECURSE ${PLUMB_FUZZ_LINKS})
file(MAKE_DIRECTORY ${PLUMB_FUZZ_LINKS}/metadata)
if(EXISTS ${PLUMB_SHARED_METADATA})
  file(GLOB_RECURSE shared_samples ${PLUMB_SHARED_METADATA}/*)
  list(FILTER shared_samples EXCLUDE REGEX "\\.txt$")
  foreach(sample ${shared_samples})
    file(RELATIVE_PATH name ${PLUMB_SHARED_METADATA} ${sample})
    string(REPLACE "/" "_" name ${name})
    file(CREATE_LINK ${sample} ${PLUMB_FUZZ_LINKS}/metadata/${name} SYMBOLIC)
  endforeach()
else()
  message(STATUS "fuzz: ${PLUMB_SHARED_METADATA} not found, fuzzing from generated seeds only")
endif()
file(MAKE_DIRECTORY ${PLUMB_FUZZ_LINKS}/sample_json ${PLUMB_FUZZ_LINKS}/sample_jpg)
file(GLOB sample_files ${PROJECT_SOURCE_DIR}/data/sample/*)
foreach(sample ${sample_files})
  get_filename_component(name ${sample} NAME)
  get_filename_component(ext ${sample} LAST_EXT)
  if(ext STREQUAL ".json")
    file(CREATE_LINK ${sample} ${PLUMB_FUZZ_LINKS}/sample_json/${name} SYMBOLIC)
  elseif(ext STREQUAL ".jpg")
    file(CREATE_LINK ${sample} ${PLUMB_FUZZ_LINKS}/sample_jpg/${name} SYMBOLIC)
  endif()
endforeach()

# Per target: the seed directories and the largest input [bytes] (metadata and images: large
# seeds are cut to their first 256 kB, where the headers are).
set(sidecar_seeds ${PLUMB_FUZZ_SEEDS}/sidecar ${PLUMB_FUZZ_LINKS}/sample_json)
set(sidecar_max_len 4096)
set(gravity_csv_seeds ${PLUMB_FUZZ_SEEDS}/gravity_csv)
set(gravity_csv_max_len 4096)
set(metadata_seeds ${PLUMB_FUZZ_SEEDS}/metadata ${PLUMB_FUZZ_LINKS}/metadata)
set(metadata_max_len 262144)
set(image_seeds ${PLUMB_FUZZ_SEEDS}/image ${PLUMB_FUZZ_LINKS}/metadata
                ${PLUMB_FUZZ_LINKS}/sample_jpg)
set(image_max_len 262144)

# Each target runs 60 s from its corpus (kept in the build dir, so later runs start from what
# earlier ones found); a crash leaves its input as fuzz/artifacts/NAME-crash-*.
foreach(source ${PLUMB_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" target ${name})
  if(NOT DEFINED ${target}_seeds)
    message(FATAL_ERROR "fuzz/CMakeLists.txt: no seeds listed for ${name}")
  endif()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE plumb_io)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${target})
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
  file(MAKE_DIRECTORY ${corpus} ${artifacts})
  # A fixed seed: CI explores the same inputs each run. RSS under ASan counts its shadow memory
  # and quarantine (image_fuzz passed 2 GB with 57 MB live), so the RSS bound is 4 GB and any single
  # allocation over 2 GB is reported on its own.
  add_test(NAME ${name}
           COMMAND ${name} -max_total_time=60 -timeout=20 -seed=1 -rss_limit_mb=4096
                   -malloc_limit_mb=2048
                   -max_len=${${target}_max_len} -print_final_stats=1
                   -artifact_prefix=${artifacts}/${target}- ${corpus} ${${target}_seeds})
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300 FIXTURES_REQUIRED plumb_fuzz_seeds)
endforeach()

# Everything the fuzz runs need (scripts/test.sh builds this and plumb_fast_tests).
add_custom_target(plumb_fuzz)
add_dependencies(plumb_fuzz plumb_fuzz_seeds)
foreach(source ${PLUMB_FUZZ_SOURCES})
  get_filename_component(name ${source} NAME_WE)
  add_dependencies(plumb_fuzz ${name})
endforeach()
