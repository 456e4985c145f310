#pragma once
// Errors a person sees. Every message is one line: what was wrong, the value, and what is
// allowed, e.g. "law.omega1 = 1.2: need ||omega1||_2 < 1 (eq. 20)".
#include <stdexcept>
#include <string>

namespace dfmrac {

/// Bad input: a scenario key, a value out of range, a matrix of the wrong size. Exit code 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A file could not be read or written. Exit code 3.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dfmrac
