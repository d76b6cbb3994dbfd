// frame_bounds (packing.hpp): the box that holds a frame, for viewers and file headers.
#include <algorithm>
#include <cmath>
#include <limits>

#include "gx/packing.hpp"

namespace gx {

Box frame_bounds(const Packing& p) {
  // A box container is its own bounds; bounds set by the producer (or read from a file: hi > lo on
  // every axis) are kept, so that a read/write round trip is exact.
  if (p.container.kind == Container::Kind::box || (p.container.box.hi.array() > p.container.box.lo.array()).all())
    return p.container.box;
  Box b;
  b.lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  b.hi = -b.lo;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double r = i < p.radius.size() ? p.radius[i] : 0.0;
    b.lo = b.lo.cwiseMin(p.position[i] - Vec3::Constant(r));
    b.hi = b.hi.cwiseMax(p.position[i] + Vec3::Constant(r));
  }
  if (p.size() == 0) b.lo = b.hi = Vec3::Zero();
  if (p.container.kind == Container::Kind::cylinder) {
    const Cylinder& c = p.container.cylinder;
    b.lo = b.lo.cwiseMin(Vec3(-c.radius, -c.radius, 0.0));
    b.hi = b.hi.cwiseMax(Vec3(c.radius, c.radius, b.hi.z()));
    const double top = std::isfinite(c.lid_z) ? c.lid_z : c.height;
    if (std::isfinite(top)) b.hi.z() = std::max(b.hi.z(), top);
  }
  return b;
}

}  // namespace gx
