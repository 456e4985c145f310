#pragma once
// Progress lines on stderr (internal): how often, and what is left at the rate so far.
#include <unistd.h>

#include <cstdio>
#include <string>

namespace dfmrac::detail {

/// Seconds between progress lines: 1 on a terminal, 5 in a log (not on a terminal).
inline double progress_interval() {
  static const double s = ::isatty(2) ? 1.0 : 5.0;
  return s;
}

/// ", about 12 s left" (s, min or h) at the rate of the `done` items that took `elapsed_s`, for `left`
/// more items; "" before the first item or after the last.
inline std::string time_left(double elapsed_s, long done, long left) {
  if (done <= 0 || left <= 0) return "";
  const double s = elapsed_s / static_cast<double>(done) * static_cast<double>(left);
  char buf[48];
  if (s < 120.0)
    std::snprintf(buf, sizeof buf, ", about %.0f s left", s);
  else if (s < 7200.0)
    std::snprintf(buf, sizeof buf, ", about %.0f min left", s / 60.0);
  else
    std::snprintf(buf, sizeof buf, ", about %.1f h left", s / 3600.0);
  return buf;
}

}  // namespace dfmrac::detail
