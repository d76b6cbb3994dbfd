// Length units of text inputs (formats.hpp: metres_per_unit).
#include <string>

#include "gx/errors.hpp"
#include "gx/formats.hpp"

namespace gx {

double metres_per_unit(const std::string& unit) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 1e-2;
  if (unit == "mm") return 1e-3;
  if (unit == "um" || unit == "\xC2\xB5m" || unit == "micron") return 1e-6;
  // Dimensionless data (d = 1, the fixtures) is taken as metres unchanged: every metric is scale-free.
  if (unit == "1" || unit == "d") return 1.0;
  throw UsageError("unknown length unit '" + unit + "' (use m, cm, mm, um, 1 or d)");
}

}  // namespace gx
