// libFuzzer target: the dump reader of gx::io (read_any on a .dump file).
#include "fuzz_common.hpp"
#include "gx/formats.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = gx::fuzz::as_file(data, size, "in.dump");
  return gx::fuzz::run([&] { (void)gx::read_any(p); });
}
