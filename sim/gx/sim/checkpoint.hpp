// Binary, versioned checkpoints holding everything a bit-identical resume needs: the effective
// configuration, the output path and frame count, the protocol stage and its counters, the RNG
// state, every per-particle array in the current (sorted) order including forces and torques, the
// neighbour list with its reference positions, the pair and wall contact history, the walls and
// the lid, the clock. Written through gx::AtomicOutput (temporary + rename): a kill during the
// write leaves the previous checkpoint intact.
#pragma once
#include <cstdint>
#include <map>
#include <string>

#include "gx/sim/dem_system.hpp"

namespace gx::sim {

struct ProtocolState {
  int stage = 0;                // Protocol::Stage
  double stage_t0 = 0.0;        // simulated time at the start of the stage (s)
  long long stage_step0 = 0;    // step count at the start of the stage
  int moved = 0;                // settle/relax: the rms velocity has exceeded the threshold once
  long long periods_done = 0;   // vibration periods completed
  std::uint64_t frames_written = 0;
  std::string rng_state;        // std::mt19937_64 text state
  double last_f6 = -1.0;
};

struct CheckpointHeader {
  std::map<std::string, std::string> config;
  std::string output_path;
  ProtocolState state;
};

void write_checkpoint(const std::string& path, const CheckpointHeader& header, const DemSystem& sys);
// Reads the header; InputError(path, ...) for anything that is not a complete checkpoint.
CheckpointHeader read_checkpoint_header(const std::string& path);
// Restores the system state (the system must have been built from the same configuration).
void read_checkpoint_state(const std::string& path, DemSystem& sys);

}  // namespace gx::sim
