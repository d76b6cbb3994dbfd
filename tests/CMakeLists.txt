# Tests mirror the source tree: tests/io <-> src, tests/analysis <-> analysis, ...
# Each folder's listed sources form one GoogleTest executable; tests/cli/*.sh are end-to-end scripts
# (every file is listed: cli.source_lists checks that none is left out).
include(GoogleTest)
# The suite's data lives in the repository: tests/data/*/SOURCE.md says where each came from.
set(GX_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(GX_TEST_DEFS GX_TEST_DATA_DIR="${GX_TEST_DATA_DIR}" GX_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    GX_BINARY_DIR="${CMAKE_BINARY_DIR}")

# gx_add_test_folder(FOLDER LIBS lib... SOURCES file.cpp...): one GoogleTest executable per folder;
# skipped when a library is not built (gx::seg without GX_WITH_SEGMENTATION).
function(gx_add_test_folder folder)
  cmake_parse_arguments(arg "" "" "LIBS;SOURCES" ${ARGN})
  foreach(lib ${arg_LIBS})
    if(NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  list(TRANSFORM arg_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/)
  set(exe gx_${folder}_tests)
  add_executable(${exe} ${arg_SOURCES})
  target_link_libraries(${exe} PRIVATE ${arg_LIBS} GTest::gtest_main)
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

gx_add_test_folder(io LIBS gx::io gx::ana SOURCES
  test_atomic_file.cpp
  test_centres_csv.cpp
  test_extxyz.cpp
  test_formats.cpp
  test_h5md.cpp
  test_lammps_dump.cpp
  test_output_policy.cpp
  test_sha256_units.cpp
  test_validate.cpp
  test_vtk_roundtrip.cpp)
gx_add_test_folder(analysis LIBS gx::ana gx::io SOURCES
  test_coarse_grain.cpp
  test_coordination.cpp
  test_granular_temperature.cpp
  test_histogram.cpp
  test_neighbours.cpp
  test_order_fixtures.cpp
  test_packing_fraction.cpp
  test_profiles.cpp
  test_regions.cpp
  test_spherical_harmonics.cpp
  test_spherical_harmonics46.cpp
  test_steinhardt.cpp
  test_structure_class.cpp
  test_voronoi.cpp
  test_wigner3j.cpp)
gx_add_test_folder(sim LIBS gx::sim gx::ana gx::io SOURCES
  test_contact_law.cpp
  test_dynamics.cpp
  test_force_kernel.cpp
  test_neighbour_list.cpp
  test_protocol.cpp)
gx_add_test_folder(segmentation LIBS gx::seg gx::ana gx::io SOURCES
  test_filters.cpp
  test_pipeline.cpp
  test_subvoxel_fit.cpp
  test_synth.cpp
  test_volume_io.cpp)
gx_add_test_folder(compare LIBS gx::cmp gx::ana gx::io SOURCES
  test_best_fit.cpp
  test_bootstrap.cpp
  test_compare_run.cpp
  test_coverage.cpp
  test_distances.cpp
  test_f6_matching.cpp
  test_permutation_1d.cpp
  test_stages.cpp)
gx_add_test_folder(study LIBS gx::study gx::sim gx::cmp gx::ana gx::io SOURCES
  test_phase_rule.cpp
  test_run_status.cpp
  test_snakemake.cpp
  test_study_spec.cpp)

# End-to-end command-line tests: each script gets the bin dir, the test-data dir and a scratch dir.
set(GX_CLI_TESTS
  analyze_cli bad_input_messages compare_bad_input compare_blind_demsim compare_dump_steps
  compare_end_to_end compare_interrupted compare_several compare_stage compare_xct_known_answer
  convert_bad_input convert_lammps_dump convert_paraview convert_roundtrip demsim_small
  docs_commands full_disk h5_damaged h5_huge_shapes help_and_version interop_lammps
  interop_mdanalysis interop_paraview lammps_orientorder_crosscheck option_ranges outputs_metadata
  outputs_never_inputs outputs_special_files repo_standalone seg_bad_input seg_roundtrip
  source_lists study_mini study_report_browser study_slurm)
foreach(name ${GX_CLI_TESTS})
  set(script ${CMAKE_CURRENT_SOURCE_DIR}/cli/${name}.sh)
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
