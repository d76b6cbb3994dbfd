// Provenance helpers (formats.hpp: utc_now_iso8601).
#include <ctime>
#include <string>

#include "gx/formats.hpp"

namespace gx {

std::string utc_now_iso8601() {
  std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace gx
