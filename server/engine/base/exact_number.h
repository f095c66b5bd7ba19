// A double as the cache key's canonical text writes it (README, "Cache key"): %.17g, which
// round-trips every double, so equal texts mean equal values.
#pragma once

#include <cstdio>
#include <string>

namespace probebake::engine {

inline std::string ExactNumber(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace probebake::engine
