#include "gx/study/frame_merge.hpp"

#include "gx/errors.hpp"
#include "gx/h5md.hpp"

namespace gx::study {

void attach_frames(const std::string& demsim_h5, const std::vector<std::string>& frame_files, const std::string& out) {
  Trajectory run = read_h5md(demsim_h5);
  const std::size_t n = run.frames.size();
  if (n == 0) throw InputError(demsim_h5, "no frames");
  if (frame_files.size() != n)
    throw InputError(demsim_h5, "has " + std::to_string(n) + " frames but " + std::to_string(frame_files.size()) +
                                    " frame files were given");
  Trajectory merged;
  merged.parameters = run.parameters;
  for (std::size_t k = 0; k < n; ++k) {
    Packing f = read_h5md_frame(frame_files[k], 0);
    const Packing& raw = run.frames[k];
    if (f.size() != raw.size() || f.id != raw.id || f.step != raw.step)
      throw InputError(frame_files[k], "is not frame " + std::to_string(k) + " of " + demsim_h5 +
                                           " (particles, ids or step differ)");
    merged.frames.push_back(std::move(f));
  }
  write_h5md(out, merged);
}

}  // namespace gx::study
