# gx::sim — the built-in DEM simulator.
file(GLOB GX_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gx/sim/*.cpp)
if(GX_SIM_SOURCES)
  add_library(gx_sim ${GX_SIM_SOURCES})
  add_library(gx::sim ALIAS gx_sim)
  target_include_directories(gx_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(gx_sim PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus)
  # sqrt without the errno branch in the contact kernel (no other math-library behaviour changes).
  target_compile_options(gx_sim PRIVATE -fno-math-errno)
endif()
