// compare's inputs as users type them: `--exp A [--exp B ...]` and `--sim S1 [--sim S2 ...]`, each
// a file, a quoted pattern ("runs/*.h5"), or (one --sim) the dump files of one run.
//   - every experiment file is one experiment (an exp.h5 holds one frame);
//   - an .h5/.hdf5/.h5md file is one simulation, so a pattern or list of them is several;
//   - dump/xyz/csv files (or a dump pattern) given to one --sim are the frames of one run.
#pragma once
#include <string>
#include <vector>

namespace gx::cmp {

struct CompareInputs {
  std::vector<std::string> exps;               // one file each
  std::vector<std::vector<std::string>> sims;  // the argument(s) of one simulation each (read_any)
};

// Throws InputError when a pattern matches nothing, UsageError when nothing is given.
CompareInputs group_inputs(const std::vector<std::string>& exp_args,
                           const std::vector<std::vector<std::string>>& sim_groups);

}  // namespace gx::cmp
