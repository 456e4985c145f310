#pragma once
// What every fuzz target checks: the reader either accepts the input or throws InputError/IoError
// with a one-line message. Any other exception escapes (libFuzzer reports it as a crash), as do
// sanitizer reports, hangs (-timeout) and runaway memory (-rss_limit_mb / -malloc_limit_mb).
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dfmrac/error.hpp"

namespace dfmrac::fuzz {

/// The folder the fuzzed files are "in" (their relative scenario and CSV references resolve here).
inline std::string data_dir() { return std::string(DFMRAC_SOURCE_DIR) + "/tests/fuzz/data"; }

inline void require_one_line(const char* what) {
  const std::string s(what);
  if (s.empty() || s.find_first_of("\n\r") != std::string::npos) {
    std::fprintf(stderr, "fuzz: error message is empty or not one line: [%s]\n", what);
    std::abort();
  }
}

template <class F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    require_one_line(e.what());
  } catch (const IoError& e) {
    require_one_line(e.what());
  }
}

}  // namespace dfmrac::fuzz
