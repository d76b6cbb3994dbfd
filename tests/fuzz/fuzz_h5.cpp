// libFuzzer target: the h5 reader of gx::io (read_any on a .h5 file).
#include "fuzz_common.hpp"
#include "gx/formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = gx::fuzz::as_file(data, size, "in.h5");
  return gx::fuzz::run([&] { (void)gx::read_any(p); });
}
