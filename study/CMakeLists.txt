# gx::study — the paper's study: a matrix of demsim runs expanded from a study file, driven by
# Snakemake (locally or on Slurm), and the trajectory figures of the seed paper's Figs. 1-8.
add_library(gx_study
  gx/study/study_spec.cpp
  gx/study/study_plan.cpp
  gx/study/run_status.cpp
  gx/study/frame_merge.cpp
  gx/study/study_data.cpp
  gx/study/phase_rule.cpp
  gx/study/study_figures.cpp
  gx/study/map_figures.cpp
  gx/study/study_report.cpp
  gx/study/snakemake.cpp)
add_library(gx::study ALIAS gx_study)
target_include_directories(gx_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gx_study PUBLIC gx::sim gx::cmp gx::ana gx::io)
target_link_libraries(gx_study PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
# Where the shipped workflow (workflow/Snakefile) is found: beside the installed tools
# (../share/granxtal/workflow), else in this source tree.
target_compile_definitions(gx_study PRIVATE GX_SOURCE_WORKFLOW_DIR="${PROJECT_SOURCE_DIR}/workflow")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/workflow/ DESTINATION share/granxtal/workflow USE_SOURCE_PERMISSIONS)
