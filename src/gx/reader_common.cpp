#include "gx/reader_common.hpp"

#include <cmath>

#include "gx/errors.hpp"
#include "gx/text_scan.hpp"

namespace gx::detail {

Provenance input_provenance(const std::string& path) {
  Provenance p;
  p.input_path = path;
  p.input_sha256 = sha256_file(path);
  return p;
}

double default_radius_m(const ReadOptions& options) {
  if (!(options.default_radius > 0)) return 0.0;
  return options.default_radius * metres_per_unit(options.length_unit);
}

void set_bounding_box(Packing& p) {
  if (p.container.kind == Container::Kind::box || p.size() == 0) return;
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double r = i < p.radius.size() ? p.radius[i] : 0.0;
    lo = lo.cwiseMin(p.position[i] - Vec3::Constant(r));
    hi = hi.cwiseMax(p.position[i] + Vec3::Constant(r));
  }
  p.container.box.lo = lo;
  p.container.box.hi = hi;
  p.container.box.periodic = {false, false, false};
}

void apply_cylinder_option(Trajectory& t, const ReadOptions& options, const std::string& source) {
  if (!(options.cylinder_radius > 0)) return;
  const double radius = options.cylinder_radius * metres_per_unit(options.length_unit);
  for (Packing& p : t.frames) {
    if (p.container.periodic())
      throw UsageError("a cylinder radius was given but " + source + " has a periodic box");
    for (std::size_t i = 0; i < p.size(); ++i) {
      double rho = std::hypot(p.position[i].x(), p.position[i].y());
      // Relative slack for rounding of the input text only.
      if (rho > radius * (1 + 1e-9))
        throw InputError(source, "particle " + std::string(i < p.id.size() ? "id " + std::to_string(p.id[i]) : "row " + std::to_string(i)) +
                                     " lies outside the cylinder of radius " + text::format_double(radius) +
                                     " m (axis distance " + text::format_double(rho) +
                                     " m): the data must be in the container frame, axis z through x = y = 0");
    }
    p.container.kind = Container::Kind::cylinder;
    p.container.cylinder = Cylinder{};
    p.container.cylinder.radius = radius;
  }
}

void finish_trajectory(Trajectory& t, const ReadOptions& options, const std::string& source, bool validate) {
  apply_cylinder_option(t, options, source);
  for (Packing& p : t.frames) set_bounding_box(p);
  if (validate) validate_trajectory(t, source);
}

}  // namespace gx::detail
