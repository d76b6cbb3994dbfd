# libFuzzer targets for the readers of gx::io and gx::sim (tools/fuzz.sh builds them with clang and
# runs them on the corpus in tests/fuzz/corpus/TARGET). Only with -DGX_FUZZ=ON and a clang compiler.
# The XCT volume readers (TIFF, MHA, NRRD in gx::seg) are not among them: Debian 12's ITK headers
# refuse every compiler but GCC ("Unsupported compiler"), and libFuzzer needs clang.
set(GX_FUZZ_TARGETS dump xyz csv h5 toml checkpoint)
foreach(t ${GX_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE gx::io gx::sim)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  set_target_properties(fuzz_${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endforeach()
