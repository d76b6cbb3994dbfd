# gx::cmp — experiment vs simulation: matching at equal F6, distribution distances, figures, report.
set(GX_CMP_SOURCES
  gx/cmp/ana_bridge.cpp
  gx/cmp/best_fit.cpp
  gx/cmp/bootstrap.cpp
  gx/cmp/compare_run.cpp
  gx/cmp/distances.cpp
  gx/cmp/f6_matching.cpp
  gx/cmp/figures.cpp
  gx/cmp/gnuplot_figure.cpp
  gx/cmp/inputs.cpp
  gx/cmp/multi_compare.cpp
  gx/cmp/multi_report.cpp
  gx/cmp/permutation_1d.cpp
  gx/cmp/report.cpp
  gx/cmp/report_text.cpp
  gx/cmp/side_metrics.cpp
  gx/cmp/stages.cpp
  gx/cmp/synthetic.cpp)
add_library(gx_cmp ${GX_CMP_SOURCES})
add_library(gx::cmp ALIAS gx_cmp)
target_include_directories(gx_cmp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gx_cmp PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX)
target_link_libraries(gx_cmp PRIVATE Boost::headers)
