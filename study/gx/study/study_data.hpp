// What the study report reads (gx-study report): the plan (study.json) and, for every finished
// run, its sim.h5: the per-frame series of Figs. 1, 3, 4, 6 and 8, and the particles of the
// frames the maps need (Figs. 1, 2, 4, 5, 6, 7). Frames are chosen by vibration periods
// (observable "periods"; stage 0 settled, 1 vibrating, 2 relaxed).
//
// Which run a panel shows (docs/study.md "Report"): for a geometry g and an amplitude a, the run
// with those values and the first value of every other axis (in the paper's matrix: mu = 0, the
// first seed); Fig. 8 varies the friction axis instead.
#pragma once
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gx/packing.hpp"

namespace gx::study {

struct Series {  // one value per frame, in file order
  std::vector<double> periods, time, F6, F6_cw, F6_bw, F6_core, gamma, phi_voronoi_mean;
  std::vector<double> GT_mean, GT_HC, GT_MO, GT_LL;
  std::vector<double> n_distorted_cw, n_rupture_cw;  // Fig. 6 classes among the CW particles
  std::vector<int> stage;
  std::size_t size() const { return periods.size(); }
  int last_vibrating() const;  // index of the last stage-0/1 frame, -1 when none
  int relaxed() const;         // index of the last stage-2 frame, -1 when none
  int settled() const;         // index of the first stage-0 frame, -1 when none
  int nearest(double periods) const;  // the stage-0/1 frame closest to this period count, -1 when none
};

struct RunData {
  std::string hash, label;
  std::map<std::string, std::string> axes;
  bool done = false;
  std::string sim_path;
  Series series;
  std::map<int, Packing> frames;  // kept frames, by index
  double diameter = 0;            // mean particle diameter (m)
  double container_radius = 0;    // m
};

class StudyData {
 public:
  // Reads DIR/study.json and every finished run. InputError without a study.json.
  void load(const std::string& dir);
  const std::vector<RunData>& runs() const { return runs_; }
  const std::vector<std::string>& values(const std::string& axis) const;  // axis values, in order
  std::string geometry_axis, amplitude_axis, friction_axis;
  std::vector<double> periods;       // the columns of Figs. 2 and 5
  std::vector<std::string> fig5;     // the geometries of Fig. 5
  std::string name;
  // The run with these axis values and the first value of every other axis; nullptr when it is
  // not in the plan or not finished.
  const RunData* pick(const std::map<std::string, std::string>& fixed) const;
  // Its frame closest to `periods` (stage 0/1), or the relaxed frame with periods < 0.
  const Packing* frame(const RunData& r, double periods) const;

 private:
  void load_plan(const std::filesystem::path& root, const nlohmann::json& plan);
  std::vector<RunData> runs_;
  std::map<std::string, std::vector<std::string>> axis_values_;
  std::vector<std::string> axis_order_;
};

}  // namespace gx::study
