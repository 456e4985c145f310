#pragma once
// Errors a person sees. Every message is one line: what was wrong, the value, and what is
// allowed, e.g. "law.omega1 = 1.2: need ||omega1||_2 < 1 (eq. 20)". The line is guaranteed: a
// control character that came from the input (a newline inside a TOML string, say) is written as
// an escape (\n, \t, \xHH), so a message can never break into several lines.
#include <stdexcept>
#include <string>

namespace dfmrac {

/// `text` with every control character (below 0x20, and 0x7f) written as an escape.
inline std::string one_line(const std::string& text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != 0x7f)
      out += ch;
    else if (c == '\n')
      out += "\\n";
    else if (c == '\r')
      out += "\\r";
    else if (c == '\t')
      out += "\\t";
    else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 0xf];
    }
  }
  return out;
}

/// The key of element `i` (0-based, as C++ counts) of the array `key`, as every message and every
/// `--set` path writes it: 1-based, as the files number states, channels and members
/// (`element_key("actuators.channels", 0)` is "actuators.channels[1]").
inline std::string element_key(const std::string& key, std::size_t i) {
  return key + "[" + std::to_string(i + 1) + "]";
}

/// Bad input: a scenario key, a value out of range, a matrix of the wrong size. Exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(one_line(what)) {}
};

/// A file could not be read or written. Exit code 3.
class IoError : public std::runtime_error {
 public:
  explicit IoError(const std::string& what) : std::runtime_error(one_line(what)) {}
};

/// A long command stopped by Ctrl-C / SIGTERM; what it wrote resumes (--resume). Exit code 130.
class Interrupted : public std::runtime_error {
 public:
  explicit Interrupted(const std::string& what) : std::runtime_error(one_line(what)) {}
};

}  // namespace dfmrac
