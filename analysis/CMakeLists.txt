# gx::ana — the one metric back-end for experiment and simulation.
file(GLOB GX_ANA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gx/ana/*.cpp)
if(GX_ANA_SOURCES)
  add_library(gx_ana ${GX_ANA_SOURCES})
  add_library(gx::ana ALIAS gx_ana)
  target_include_directories(gx_ana PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(gx_ana PUBLIC gx::io OpenMP::OpenMP_CXX)
endif()
