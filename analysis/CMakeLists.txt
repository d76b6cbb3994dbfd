# gx::ana — the one metric back-end for experiment and simulation.
set(GX_ANA_SOURCES
  gx/ana/coarse_grain.cpp
  gx/ana/coordination.cpp
  gx/ana/granular_temperature.cpp
  gx/ana/histogram.cpp
  gx/ana/neighbours.cpp
  gx/ana/order_analysis.cpp
  gx/ana/order_index.cpp
  gx/ana/packing_fraction.cpp
  gx/ana/profiles.cpp
  gx/ana/regions.cpp
  gx/ana/spherical_harmonics.cpp
  gx/ana/steinhardt.cpp
  gx/ana/structure_class.cpp
  gx/ana/voronoi.cpp
  gx/ana/wigner3j.cpp)
add_library(gx_ana ${GX_ANA_SOURCES})
add_library(gx::ana ALIAS gx_ana)
target_include_directories(gx_ana PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gx_ana PUBLIC gx::io OpenMP::OpenMP_CXX)
