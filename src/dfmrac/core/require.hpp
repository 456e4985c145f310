// One-line checks of one input value, each throwing the catalogue's message "key = value: need ..."
// (the value in its shortest round-trip form, format_number), so that every parser words a rule
// the same way. `note` follows the rule: " (0: no servo)".
#pragma once

#include <cmath>
#include <string>

#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac::detail {

[[noreturn]] inline void refuse(const std::string& key, double v, const char* rule, const char* note = "") {
  throw InputError(key + " = " + format_number(v) + ": need " + rule + note);
}

/// v > 0 and finite.
inline void require_finite_positive(double v, const std::string& key, const char* note = "") {
  if (!(v > 0.0) || !std::isfinite(v)) refuse(key, v, "a finite value > 0", note);
}
/// v >= 0 and finite.
inline void require_finite_nonnegative(double v, const std::string& key, const char* note = "") {
  if (!(v >= 0.0) || !std::isfinite(v)) refuse(key, v, "a finite value >= 0", note);
}
/// v > 0; infinity allowed (no limit).
inline void require_positive(double v, const std::string& key) {
  if (!(v > 0.0)) refuse(key, v, "> 0");
}
/// v >= 0; infinity allowed.
inline void require_nonnegative(double v, const std::string& key) {
  if (!(v >= 0.0)) refuse(key, v, ">= 0");
}

}  // namespace dfmrac::detail
