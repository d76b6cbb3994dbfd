# gx::cmp — experiment vs simulation: matching at equal F6, distribution distances, figures, report.
file(GLOB GX_CMP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gx/cmp/*.cpp)
if(GX_CMP_SOURCES)
  add_library(gx_cmp ${GX_CMP_SOURCES})
  add_library(gx::cmp ALIAS gx_cmp)
  target_include_directories(gx_cmp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(gx_cmp PUBLIC gx::ana gx::io OpenMP::OpenMP_CXX)
  target_link_libraries(gx_cmp PRIVATE Boost::headers)
endif()
