# Tests mirror the source tree: tests/io <-> src, tests/analysis <-> analysis, ...
# Each folder's *.cpp files form one GoogleTest executable; tests/cli/*.sh are end-to-end scripts.
include(GoogleTest)
# The suite's data lives in the repository: tests/data/*/SOURCE.md says where each came from.
set(GX_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(GX_TEST_DEFS GX_TEST_DATA_DIR="${GX_TEST_DATA_DIR}" GX_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    GX_BINARY_DIR="${CMAKE_BINARY_DIR}")

function(gx_add_test_folder folder)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  set(exe gx_${folder}_tests)
  add_executable(${exe} ${srcs})
  target_link_libraries(${exe} PRIVATE ${ARGN} GTest::gtest_main)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${exe} PRIVATE ${GX_TEST_DEFS})
  # The compare folder holds the coverage study (Coverage.*, R = 400 repeats: minutes, not seconds);
  # its tests get 30 minutes instead of tools/test.sh's 10.
  set(timeout 600)
  if(folder STREQUAL "compare")
    set(timeout 1800)
  endif()
  gtest_discover_tests(${exe} DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${folder} TIMEOUT ${timeout})
endfunction()

gx_add_test_folder(io gx::io gx::ana)
gx_add_test_folder(analysis gx::ana gx::io)
gx_add_test_folder(sim gx::sim gx::ana gx::io)
gx_add_test_folder(segmentation gx::seg gx::ana gx::io)
gx_add_test_folder(compare gx::cmp gx::ana gx::io)
gx_add_test_folder(study gx::study gx::sim gx::cmp gx::ana gx::io)

# End-to-end command-line tests: each script gets the bin dir, the test-data dir and a scratch dir.
file(GLOB GX_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${GX_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name}
           COMMAND bash ${script} ${CMAKE_BINARY_DIR}/bin ${GX_TEST_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli_scratch/${name}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  # Exit 77: the tool the script needs is missing. ctest reports it SKIPPED (never a pass), and
  # tools/test.sh fails when any test was skipped.
  set_tests_properties(cli.${name} PROPERTIES LABELS cli SKIP_RETURN_CODE 77)
endforeach()
# Tests that keep both cores busy (a study on 2 cores, the local Slurm's jobs, demsim --threads 2 in
# the docs' commands) never run at the same time as one another: a 2-thread demsim on cores shared
# with another busy process ran 27x slower (1.5e6 instead of 4e7 particle-steps/s, measured
# 2026-12-22). They may run beside the single-threaded tests, so that the suite stays short.
foreach(t cli.study_mini cli.study_report_browser cli.study_slurm cli.docs_commands)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES RESOURCE_LOCK two_cores COST 500)  # long: start early
  endif()
endforeach()
