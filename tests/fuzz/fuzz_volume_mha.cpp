// Fuzz target (AFL++ through libAFLDriver): the XCT volume readers of gx::seg on a .mha file
// (header, then the voxels).
#include "fuzz_common.hpp"
#include "gx/seg/volume_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = gx::fuzz::as_file(data, size, "in.mha");
  return gx::fuzz::run([&] {
    (void)gx::seg::read_volume_info(p);
    (void)gx::seg::read_volume(p);
  });
}
