// The spec converters' shared checks (spec_convert.cpp, plan_convert.cpp): every failure is an
// EngineError(kInvalidSpec) whose message starts with the field's name.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "contract/spec_json.h"
#include "engine/base/errors.h"

namespace probebake::service::spec_checks {

[[noreturn]] inline void Fail(const std::string& field, const std::string& what) {
  throw engine::EngineError(engine::ErrorCode::kInvalidSpec, field + ": " + what);
}

inline std::string Fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// `"<value>" is not one of "a", "b"`, and `; did you mean "a"?` when one is close.
[[noreturn]] inline void FailUnknownName(const std::string& field, const std::string& value,
                                         const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "\"" : ", \"") + n + "\"";
  const auto closest = contract::ClosestName(value, names);
  Fail(field, "\"" + value + "\" is not one of " + list +
                  (closest ? "; did you mean \"" + *closest + "\"?" : ""));
}

// The choice named `value` (`empty_value` for ""), else a failure listing the names.
template <typename E>
E Choose(const std::string& field, const std::string& value,
         std::initializer_list<std::pair<const char*, E>> choices, E empty_value) {
  if (value.empty()) return empty_value;
  std::vector<std::string> names;
  for (const auto& [name, v] : choices) {
    if (value == name) return v;
    names.emplace_back(name);
  }
  FailUnknownName(field, value, names);
}

// `v` when finite and within [lo, hi] (or (lo, hi] with `lo_open`).
inline double CheckRange(const std::string& field, double v, double lo, double hi,
                         bool lo_open = false) {
  if (!std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo)) {
    Fail(field, Fmt(v) + " is outside " + (lo_open ? "(" : "[") + Fmt(lo) + ", " + Fmt(hi) + "]");
  }
  return v;
}

}  // namespace probebake::service::spec_checks
