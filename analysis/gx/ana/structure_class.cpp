#include "gx/ana/structure_class.hpp"

#include <cmath>

namespace gx::ana {

const StructureReference kStructureReferences[3] = {
    {kClassFCC, 0.574524259714, -0.159317373133},
    {kClassHCP, 0.484761685224, 0.134097046880},
    {kClassSurfaceHexagon, 0.361913588184, -0.158623255729},
};

const char* structure_class_name(int32_t cls) {
  switch (cls) {
    case kClassOther: return "other";
    case kClassFCC: return "fcc";
    case kClassHCP: return "hcp";
    case kClassSurfaceHexagon: return "surface_hexagon";
    case kClassBCC: return "bcc";
    case kClassDistortedHCP: return "distorted_hcp";
    case kClassRupture: return "rupture";
    default: return "unknown";
  }
}

int32_t classify_structure(double q6, double w4, double w6, const StructureClassOptions& o) {
  if (!std::isfinite(q6) || !std::isfinite(w4) || !std::isfinite(w6)) return kClassOther;
  if (w6 <= o.ico_w6_max) return kClassOther;
  int32_t best = kClassOther;
  double best_d2 = o.window * o.window;
  const auto consider = [&](int32_t cls, double rq6, double rw4) {
    const double a = (q6 - rq6) / o.q6_scale, b = (w4 - rw4) / o.w4_scale;
    const double d2 = a * a + b * b;
    if (d2 <= best_d2) {
      best_d2 = d2;
      best = cls;
    }
  };
  if (w6 > o.bcc_w6_min) {
    consider(kClassBCC, o.bcc_q6, o.bcc_w4);
    if (best == kClassBCC) return best;  // W6 > 0 inside BCC's window: BCC (FCC/HCP have W6 < 0)
  }
  for (const auto& r : kStructureReferences) consider(r.cls, r.q6, r.w4);
  return best;
}

int32_t fig6_class(double q6, double w4) {
  if (q6 >= 0.465 && q6 <= 0.505) {
    if (w4 >= 0.08) return kClassDistortedHCP;
    if (std::abs(w4) <= 0.02) return kClassRupture;
  }
  return kClassOther;
}

}  // namespace gx::ana
