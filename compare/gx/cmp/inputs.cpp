#include "gx/cmp/inputs.hpp"

#include <algorithm>
#include <filesystem>

#include "gx/errors.hpp"
#include "gx/formats.hpp"

namespace gx::cmp {
namespace {

bool is_h5(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e == ".h5" || e == ".hdf5" || e == ".h5md";
}

}  // namespace

CompareInputs group_inputs(const std::vector<std::string>& exp_args,
                           const std::vector<std::vector<std::string>>& sim_groups) {
  CompareInputs in;
  for (const auto& a : exp_args)
    for (auto& f : expand_file_pattern(a)) in.exps.push_back(std::move(f));
  for (const auto& group : sim_groups) {
    if (group.empty()) continue;
    std::vector<std::string> files;
    for (const auto& a : group)
      for (auto& f : expand_file_pattern(a)) files.push_back(std::move(f));
    if (std::all_of(files.begin(), files.end(), is_h5)) {
      for (auto& f : files) in.sims.push_back({std::move(f)});
    } else {
      in.sims.push_back(group);  // the frames of one run, read as given (a pattern stays a pattern)
    }
  }
  if (in.exps.empty() || in.sims.empty()) throw UsageError("--exp, --sim and -o are required");
  return in;
}

}  // namespace gx::cmp
