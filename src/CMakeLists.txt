# gx::io — packing data, file formats, provenance, atomic outputs.
configure_file(gx/version.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/gx/version.hpp @ONLY)
set(GX_IO_SOURCES
  gx/atomic_file.cpp
  gx/centres_csv.cpp
  gx/extxyz.cpp
  gx/frame_bounds.cpp
  gx/h5_heap_check.cpp
  gx/h5md.cpp
  gx/interrupt.cpp
  gx/lammps_dump.cpp
  gx/output_policy.cpp
  gx/provenance.cpp
  gx/read_any.cpp
  gx/reader_common.cpp
  gx/sha256.cpp
  gx/text_scan.cpp
  gx/units.cpp
  gx/validate.cpp
  gx/vtk_writer.cpp)
add_library(gx_io ${GX_IO_SOURCES})
add_library(gx::io ALIAS gx_io)
target_include_directories(gx_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gx_io PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ${HDF5_LIBRARIES})
target_link_libraries(gx_io PRIVATE OpenSSL::Crypto)
target_include_directories(gx_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_compile_definitions(gx_io PUBLIC ${HDF5_DEFINITIONS})
