# Fuzz targets for every reader (tools/fuzz.sh builds and runs them on the corpus in
# tests/fuzz/corpus/TARGET). Each target is one libFuzzer entry point, LLVMFuzzerTestOneInput.
# - GX_FUZZ_ENGINE=libfuzzer (clang): the readers of gx::io and gx::sim, linked with libFuzzer.
# - GX_FUZZ_ENGINE=afl (afl-g++): the XCT volume readers of gx::seg (TIFF, MHA, NRRD), with the
#   main() of afl_main.cpp, which runs the same entry point on one input under afl-fuzz. Debian
#   12's ITK headers refuse every compiler but GCC ("Unsupported compiler"), and libFuzzer needs
#   clang.
if(GX_FUZZ_ENGINE STREQUAL "afl")
  set(GX_FUZZ_TARGETS volume_tif volume_mha volume_nrrd)
else()
  set(GX_FUZZ_TARGETS dump xyz csv h5 toml checkpoint)
endif()
foreach(t ${GX_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE gx::io gx::sim)
  if(t MATCHES "^volume_")
    target_sources(fuzz_${t} PRIVATE afl_main.cpp)
    target_link_libraries(fuzz_${t} PRIVATE gx::seg)
  else()
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
