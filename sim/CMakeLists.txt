# gx::sim — the built-in DEM simulator.
set(GX_SIM_SOURCES
  gx/sim/checkpoint.cpp
  gx/sim/config.cpp
  gx/sim/contact_model.cpp
  gx/sim/dem_system.cpp
  gx/sim/liggghts_export.cpp
  gx/sim/neighbour_list.cpp
  gx/sim/protocol.cpp
  gx/sim/trajectory_writer.cpp)
add_library(gx_sim ${GX_SIM_SOURCES})
add_library(gx::sim ALIAS gx_sim)
target_include_directories(gx_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gx_sim PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
# sqrt without the errno branch in the contact kernel (no other math-library behaviour changes).
target_compile_options(gx_sim PRIVATE -fno-math-errno)
