// libFuzzer target: demsim checkpoints (header, then the state into a system built from the
// header's own configuration, as `demsim resume` does).
#include "fuzz_common.hpp"
#include "gx/sim/checkpoint.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string p = gx::fuzz::as_file(data, size, "in.ckpt");
  return gx::fuzz::run([&] {
    const gx::sim::CheckpointHeader h = gx::sim::read_checkpoint_header(p);
    gx::sim::Config c;
    c.set_all(h.config);
    const gx::sim::RunSettings s = gx::sim::derive_settings(c);
    gx::sim::DemSystem sys(s.system, gx::sim::Walls{});
    gx::sim::read_checkpoint_state(p, sys);
  });
}
