// libFuzzer target: demsim's TOML protocol reader and the settings derived from it.
#include "fuzz_common.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = gx::fuzz::as_file(data, size, "in.toml");
  return gx::fuzz::run([&] {
    gx::sim::Config c;
    c.load_toml(p);
    (void)gx::sim::derive_settings(c);
  });
}
