# gx::cli — what every tool's main() shares (gx/cli_main.hpp: common options, exceptions to exit
# codes); the command-line parser (CLI11) is a dependency of the programs only, not of the libraries.
add_library(gx_cli INTERFACE)
add_library(gx::cli ALIAS gx_cli)
target_include_directories(gx_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gx_cli INTERFACE gx::io CLI11::CLI11)

# Thin executables over the libraries. Build-tree names are the design card's (compare, analyze, ...);
# installation adds gx- prefixed aliases beside them (ImageMagick also installs a `compare`).
function(gx_add_tool name source)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    return()
  endif()
  foreach(lib ${ARGN})
    if(NOT TARGET ${lib})
      return()
    endif()
  endforeach()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE gx::cli ${ARGN})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
  install(TARGETS ${name} RUNTIME DESTINATION bin)
  if(NOT name MATCHES "^gx-")
    install(CODE "execute_process(COMMAND ${CMAKE_COMMAND} -E create_symlink ${name} \$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/bin/gx-${name})")
  endif()
endfunction()

gx_add_tool(gx-convert convert_main.cpp gx::io gx::ana)
gx_add_tool(analyze analyze_main.cpp gx::ana gx::io)
gx_add_tool(demsim demsim_main.cpp gx::sim gx::ana gx::io)
gx_add_tool(xct2centroids xct2centroids_main.cpp gx::seg gx::ana gx::io)
gx_add_tool(xct-synth xct_synth_main.cpp gx::seg gx::io)
gx_add_tool(compare compare_main.cpp gx::cmp gx::ana gx::io)
gx_add_tool(gx-study study_main.cpp gx::study gx::sim gx::cmp gx::ana gx::io)
