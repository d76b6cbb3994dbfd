# gx::io — packing data, file formats, provenance, atomic outputs.
configure_file(gx/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/gx/version.hpp @ONLY)
file(GLOB GX_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gx/*.cpp)
add_library(gx_io ${GX_IO_SOURCES})
add_library(gx::io ALIAS gx_io)
target_include_directories(gx_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gx_io PUBLIC Eigen3::Eigen CLI11::CLI11 nlohmann_json::nlohmann_json
  ${HDF5_LIBRARIES})
target_link_libraries(gx_io PRIVATE OpenSSL::Crypto)
target_include_directories(gx_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gx_io PUBLIC ${HDF5_DEFINITIONS})
