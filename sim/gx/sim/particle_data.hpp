// Particle state in structure-of-arrays layout (the force loop streams each component).
// Positions in the lab frame (m): axis z, origin at the bottom plate's rest position.
#pragma once
#include <cstdint>
#include <vector>

namespace gx::sim {

struct ParticleData {
  std::vector<double> x, y, z;        // position (m)
  std::vector<double> vx, vy, vz;     // velocity (m/s)
  std::vector<double> wx, wy, wz;     // angular velocity (rad/s)
  std::vector<double> fx, fy, fz;     // force (N), contact + gravity
  std::vector<double> tx, ty, tz;     // torque (N m)
  std::vector<double> radius, mass;   // m, kg
  std::vector<double> inv_mass, inv_inertia;  // 1/m, 1/I with I = 2/5 m r^2
  std::vector<int64_t> id;

  std::size_t size() const { return x.size(); }

  void add(int64_t pid, double px, double py, double pz, double r, double density) {
    const double m = density * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r;
    x.push_back(px); y.push_back(py); z.push_back(pz);
    for (auto* v : {&vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz, &tx, &ty, &tz}) v->push_back(0.0);
    radius.push_back(r);
    mass.push_back(m);
    inv_mass.push_back(1.0 / m);
    inv_inertia.push_back(1.0 / (0.4 * m * r * r));
    id.push_back(pid);
  }

  std::vector<std::vector<double>*> double_arrays() {
    return {&x, &y, &z, &vx, &vy, &vz, &wx, &wy, &wz, &fx, &fy, &fz,
            &tx, &ty, &tz, &radius, &mass, &inv_mass, &inv_inertia};
  }

  // Reorders every array: new index k holds old index new_to_old[k].
  void permute(const std::vector<uint32_t>& new_to_old) {
    std::vector<double> tmp(size());
    for (auto* a : double_arrays()) {
      for (std::size_t k = 0; k < tmp.size(); ++k) tmp[k] = (*a)[new_to_old[k]];
      a->swap(tmp);
    }
    std::vector<int64_t> ti(size());
    for (std::size_t k = 0; k < ti.size(); ++k) ti[k] = id[new_to_old[k]];
    id.swap(ti);
  }
};

}  // namespace gx::sim
