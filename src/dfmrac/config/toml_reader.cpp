#include "dfmrac/config/toml_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "dfmrac/config/input_files.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/linalg.hpp"

namespace dfmrac::detail {

namespace {
std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool as_double(const toml::node& n, double& out) {
  if (auto v = n.as_floating_point()) {
    out = v->get();
    return true;
  }
  if (auto v = n.as_integer()) {
    out = static_cast<double>(v->get());
    return true;
  }
  return false;
}
}  // namespace

TableReader::TableReader(const toml::table& table, std::string path, std::vector<std::string> allowed)
    : table_(table), path_(std::move(path)) {
  const std::set<std::string> ok(allowed.begin(), allowed.end());
  for (const auto& [k, v] : table) {
    const std::string name(k.str());
    if (!ok.count(name))
      throw InputError(
          "unknown key '" + key(name) + "'" +
          (allowed.empty() ? std::string(" (this table takes no keys)") : " (allowed here: " + join(allowed) + ")"));
  }
}

void TableReader::require(const std::string& k, const char* what) const {
  if (!has(k)) throw InputError("missing key '" + key(k) + "': need " + what);
}

double TableReader::number(const std::string& k, double fallback) const {
  const toml::node* n = table_.get(k);
  if (!n) return fallback;
  double v;
  if (!as_double(*n, v)) throw InputError(key(k) + ": need a number, got " + type_name(*n));
  return v;
}

long TableReader::integer(const std::string& k, long fallback) const {
  const toml::node* n = table_.get(k);
  if (!n) return fallback;
  if (auto v = n->as_integer()) return static_cast<long>(v->get());
  throw InputError(key(k) + ": need an integer, got " + type_name(*n));
}

long TableReader::integer_in(const std::string& k, long fallback, long lo, long hi) const {
  const long v = integer(k, fallback);
  if (v < lo || v > hi)
    throw InputError(key(k) + " = " + std::to_string(v) + ": need an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  return v;
}

std::vector<int> TableReader::indices(const std::string& k, long max, const std::string& what) const {
  std::vector<int> out;
  const toml::node* n = table_.get(k);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) throw InputError(key(k) + ": need an array of 1-based indices (each a " + what + ")");
  if (a->empty()) return out;  // [] is the key left out (issue 31: --set plant.integrators=[] unsets it)
  for (std::size_t i = 0; i < a->size(); ++i) {
    const std::string ki = element_key(key(k), i);
    auto v = (*a)[i].as_integer();
    if (!v) throw InputError(ki + ": need an integer (a 1-based " + what + "), got " + type_name((*a)[i]));
    const std::int64_t x = v->get();
    if (x < 1 || x > max)
      throw InputError(ki + " = " + std::to_string(x) + ": need a " + what + " in [1, " + std::to_string(max) + "]");
    for (std::size_t j = 0; j < i; ++j)
      if (out[j] == x - 1)
        throw InputError(ki + " = " + std::to_string(x) + ": listed twice (also at [" + std::to_string(j + 1) + "])");
    out.push_back(static_cast<int>(x - 1));
  }
  return out;
}

bool TableReader::boolean(const std::string& k, bool fallback) const {
  const toml::node* n = table_.get(k);
  if (!n) return fallback;
  if (auto v = n->as_boolean()) return v->get();
  throw InputError(key(k) + ": need true or false, got " + type_name(*n));
}

std::string TableReader::string(const std::string& k, const std::string& fallback) const {
  const toml::node* n = table_.get(k);
  if (!n) return fallback;
  if (auto v = n->as_string()) return v->get();
  throw InputError(key(k) + ": need a string, got " + type_name(*n));
}

std::string TableReader::name(const std::string& k, const std::string& fallback) const {
  const std::string v = string(k, fallback);
  if (v.empty() || v.size() > 200 ||
      v.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
    throw InputError(key(k) + " = \"" + v + "\": need 1 to 200 letters, digits, '_' or '-' (it names an output)");
  return v;
}

std::vector<std::string> TableReader::strings(const std::string& k) const {
  std::vector<std::string> out;
  const toml::node* n = table_.get(k);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a) throw InputError(key(k) + ": need an array of strings, got " + type_name(*n));
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto v = (*a)[i].as_string();
    if (!v) throw InputError(element_key(key(k), i) + ": need a string, got " + type_name((*a)[i]));
    out.push_back(v->get());
  }
  return out;
}

const toml::table* TableReader::table(const std::string& k) const {
  const toml::node* n = table_.get(k);
  if (!n) return nullptr;
  if (auto t = n->as_table()) return t;
  throw InputError(key(k) + ": need a table, got " + type_name(*n));
}

Eigen::MatrixXd parse_matrix_csv(const std::string& text, const std::string& source, const std::string& key) {
  const std::string where = key + ".file = \"" + source + "\": ";
  if (const std::size_t nul = text.find('\0'); nul != std::string::npos)
    throw InputError(where + "line " +
                     std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<long>(nul), '\n')) +
                     " holds a NUL byte: need a text CSV");
  std::istringstream is(text);
  std::string line;
  std::getline(is, line);  // header
  std::vector<std::vector<double>> rows;
  int lineno = 1;
  while (std::getline(is, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF files
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::getline(ss, cell, ',');  // row name
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) {
      // The whole cell must be one finite number (surrounding blanks allowed): "1.5x" is an error,
      // not 1.5.
      const char* begin = cell.c_str();
      char* end = nullptr;
      const double v = std::strtod(begin, &end);
      while (*end == ' ' || *end == '\t') ++end;
      if (end == begin || *end != '\0' || !std::isfinite(v))
        throw InputError(where + "line " + std::to_string(lineno) + " has '" + cell + "', need a finite number");
      row.push_back(v);
    }
    if (!rows.empty() && row.size() != rows[0].size())
      throw InputError(where + "line " + std::to_string(lineno) + " has " + std::to_string(row.size()) +
                       " values, need " + std::to_string(rows[0].size()));
    rows.push_back(std::move(row));
  }
  if (rows.empty() || rows[0].empty()) throw InputError(where + "no matrix rows");
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows[0].size()));
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j)
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
  return M;
}

std::string read_input_file(const std::string& path, const std::string& prefix, bool record) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer; it is refused below as not regular.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw InputError(prefix + ": cannot read it (" + std::strerror(errno) + ")");
  struct FdCloser {
    int fd;
    ~FdCloser() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(prefix + ": cannot read it (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw InputError(prefix + ": cannot read it: is a directory");
  if (!S_ISREG(st.st_mode))
    throw InputError(prefix + ": cannot read it: not a regular file (a device, FIFO or socket)");
  if (record) record_input_file(st.st_dev, st.st_ino, path);
  if (st.st_size > kMaxInputBytes)
    throw InputError(prefix + ": cannot read it: " + std::to_string(st.st_size) + " bytes, need at most " +
                     std::to_string(kMaxInputBytes) + " (64 MiB)");
  std::string text;
  char buf[65536];
  while (true) {
    const ssize_t got = ::read(fd, buf, sizeof buf);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw InputError(prefix + ": cannot read it (" + std::strerror(errno) + ")");
    if (got == 0) break;
    text.append(buf, static_cast<std::size_t>(got));
    if (static_cast<long long>(text.size()) > kMaxInputBytes)
      throw InputError(prefix + ": cannot read it: more than " + std::to_string(kMaxInputBytes) + " bytes (64 MiB)");
  }
  return text;
}

Eigen::MatrixXd read_matrix_csv(const std::string& path, const std::string& key) {
  return parse_matrix_csv(read_input_file(path, key + ".file = \"" + path + "\""), path, key);
}

Eigen::MatrixXd TableReader::matrix(const std::string& k) const {
  const toml::node* n = table_.get(k);
  if (!n) return {};
  if (const toml::table* t = n->as_table()) {
    const toml::node* f = t->get("file");
    if (!f || !f->is_string() || t->size() != 1)
      throw InputError(key(k) + ": a table here must be {file = \"name.csv\"} and nothing else");
    const std::string rel = f->as_string()->get();
    const std::string path = base_.empty() || (!rel.empty() && rel[0] == '/') ? rel : base_ + "/" + rel;
    return read_matrix_csv(path, key(k));
  }
  double v;
  if (as_double(*n, v)) return Eigen::MatrixXd::Constant(1, 1, v);
  const toml::array* rows = n->as_array();
  if (!rows) throw InputError(key(k) + ": need a matrix (array of rows) or a number, got " + type_name(*n));
  if (rows->empty()) throw InputError(key(k) + ": need a non-empty matrix");
  // A flat array of numbers is a column vector.
  if (!(*rows)[0].is_array()) {
    Eigen::MatrixXd M(static_cast<Eigen::Index>(rows->size()), 1);
    for (std::size_t i = 0; i < rows->size(); ++i)
      if (!as_double((*rows)[i], M(static_cast<Eigen::Index>(i), 0)))
        throw InputError(element_key(key(k), i) + ": need a number, got " + type_name((*rows)[i]));
    return M;
  }
  const std::size_t cols = (*rows)[0].as_array()->size();
  Eigen::MatrixXd M(static_cast<Eigen::Index>(rows->size()), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < rows->size(); ++i) {
    const toml::array* row = (*rows)[i].as_array();
    if (!row) throw InputError(element_key(key(k), i) + ": need a row (array), got " + type_name((*rows)[i]));
    if (row->size() != cols) {
      std::ostringstream os;
      os << element_key(key(k), i) << " has " << row->size() << " entries: need " << cols << " like the first row";
      throw InputError(os.str());
    }
    for (std::size_t j = 0; j < cols; ++j)
      if (!as_double((*row)[j], M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j))))
        throw InputError(element_key(element_key(key(k), i), j) + ": need a number, got " + type_name((*row)[j]));
  }
  return M;
}

Eigen::VectorXd TableReader::vector(const std::string& k) const {
  const Eigen::MatrixXd M = matrix(k);
  if (M.size() && M.cols() != 1) throw InputError(key(k) + ": need a number or a flat array, got a matrix");
  return M.size() ? Eigen::VectorXd(M.col(0)) : Eigen::VectorXd();
}

namespace {

// The index just past the string that starts at text[i] (a quote): basic "..." with escapes,
// literal '...', and their multi-line forms. An unterminated string runs to the end.
std::size_t skip_string(const std::string& text, std::size_t i) {
  const char q = text[i];
  const bool multi = text.compare(i, 3, std::string(3, q)) == 0;
  const std::string close = multi ? std::string(3, q) : std::string(1, q);
  for (std::size_t j = i + close.size(); j < text.size(); ++j) {
    if (q == '"' && text[j] == '\\') {
      ++j;
      continue;
    }
    if (!multi && text[j] == '\n') return j;  // a syntax error for toml++ to report
    if (text.compare(j, close.size(), close) == 0) return j + close.size();
  }
  return text.size();
}

}  // namespace

void check_nesting(const std::string& text, const std::string& source) {
  // toml++ recurses once per table level, so text 50,000 levels deep would overflow the stack
  // before any message: count the depth first. The depth of a key is the segments of its [table]
  // header, of the dotted keys of the inline tables around it, and its own segments.
  std::vector<char> open;       // '[' (array) or '{' (inline table), innermost last
  std::vector<int> base = {0};  // per open inline table (and the top level): its keys' parent depth
  bool expect_key = true, header_line = false;
  int segments = 1, line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"' || c == '\'') {
      line += static_cast<int>(std::count(text.begin() + static_cast<long>(i),
                                          text.begin() + static_cast<long>(skip_string(text, i)), '\n'));
      i = skip_string(text, i) - 1;
      continue;
    }
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '\n') {
      ++line;
      if (open.empty()) expect_key = true, header_line = false, segments = 1;
      continue;
    }
    if (c == ' ' || c == '\t' || c == '\r') continue;
    if (expect_key && open.empty() && c == '[' && !header_line) {  // a [table] or [[array]] header
      header_line = true;
      segments = 1;
      continue;
    }
    if (header_line && (c == '.' || c == ']')) {
      if (c == '.')
        ++segments;
      else
        base[0] = segments;
      if (segments > kMaxNesting) break;
      continue;
    }
    if (header_line) continue;
    if (expect_key) {
      if (c == '.') ++segments;
      if (c == '=') {
        expect_key = false;
        segments += base.back();
        if (segments > kMaxNesting) break;
      }
      if (c == '}' && !open.empty()) {  // an empty inline table
        open.pop_back();
        base.pop_back();
        expect_key = false;
      }
      continue;
    }
    if (c == '{') {
      open.push_back('{');
      base.push_back(segments);
      expect_key = true;
      segments = 1;
    } else if (c == '[') {
      open.push_back('[');
    } else if ((c == '}' || c == ']') && !open.empty()) {
      if (open.back() == '{') base.pop_back();
      open.pop_back();
    } else if (c == ',' && !open.empty() && open.back() == '{') {
      expect_key = true;
      segments = 1;
    }
    if (open.size() > static_cast<std::size_t>(kMaxNesting)) {
      segments = kMaxNesting + 1;
      break;
    }
  }
  if (segments > kMaxNesting)
    throw InputError(source + ":" + std::to_string(line) + ": tables or arrays nested more than " +
                     std::to_string(kMaxNesting) + " levels deep (a scenario needs a few)");
}

namespace {

// The float token of toml++'s output that starts at text[i] (after '=', '[' or ','), rewritten
// shortest; `end` is set past it. A token without '.', 'e' or 'E' is an integer and stays.
std::string shortest_float(const std::string& text, std::size_t i, std::size_t& end) {
  end = text.find_first_not_of("0123456789+-.eE_", i);
  if (end == std::string::npos) end = text.size();
  std::string token = text.substr(i, end - i);
  if (token.find_first_of(".eE") == std::string::npos) return token;
  std::string out = format_number(std::strtod(token.c_str(), nullptr));
  if (out.find_first_of(".eEni") == std::string::npos) out += ".0";  // a TOML float keeps its point
  return out;
}

}  // namespace

std::string toml_text(const toml::table& table) {
  std::ostringstream os;
  os << toml::toml_formatter{table};
  const std::string text = os.str();
  std::string out;
  out.reserve(text.size());
  char before = '\n';  // the last character outside a string that is not a blank
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '"' || c == '\'') {  // a string, copied whole (a basic string's escapes included)
      std::size_t j = i + 1;
      while (j < text.size() && text[j] != c) j += (c == '"' && text[j] == '\\') ? 2 : 1;
      j = std::min(j + 1, text.size());
      out.append(text, i, j - i);
      before = c;
      i = j;
    } else if ((before == '=' || before == '[' || before == ',') &&
               (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+')) {
      std::size_t end = i;
      out += shortest_float(text, i, end);
      before = '0';
      i = end;
    } else {
      out += c;
      if (c != ' ' && c != '\t' && c != '\n') before = c;
      ++i;
    }
  }
  return out;
}

toml::table parse_toml(const std::string& text, const std::string& source) {
  check_nesting(text, source);
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& err) {
    std::ostringstream os;
    os << source << ":" << err.source().begin.line << ": " << err.description();
    throw InputError(os.str());
  }
}

namespace {

// One segment of a --set path: a key and its element indices, 1-based as in the files
// ("weights[2][1]" is the key "weights", then element 2, then element 1 of that).
struct PathSegment {
  std::string key;
  std::vector<std::size_t> indices;  // 1-based
};

PathSegment parse_segment(const std::string& seg, const std::string& assignment) {
  const auto refuse = [&](const std::string& why) { throw InputError("--set '" + assignment + "': " + why); };
  PathSegment out;
  const auto lb = seg.find('[');
  out.key = seg.substr(0, lb);
  if (out.key.empty()) refuse("empty key segment");
  for (std::size_t at = lb; at != std::string::npos && at < seg.size();) {
    const auto rb = seg.find(']', at);
    if (seg[at] != '[' || rb == std::string::npos) refuse("bad index in '" + seg + "'");
    // Digits only: a sign, blanks or a number beyond 9 digits is not an index.
    const std::string digits = seg.substr(at + 1, rb - at - 1);
    if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos ||
        std::stol(digits) < 1)
      refuse("index '" + digits + "' in '" + seg + "': need a whole number >= 1 (1-based, as in the files)");
    out.indices.push_back(static_cast<std::size_t>(std::stol(digits)));
    at = rb + 1;
  }
  return out;
}

// The element `index` (1-based) of the array `node`, named `where` in errors.
toml::node* element(toml::node* node, std::size_t index, const std::string& where, const std::string& assignment) {
  toml::array* arr = node->as_array();
  if (!arr) throw InputError("--set '" + assignment + "': '" + where + "' is not an array");
  if (index > arr->size())
    throw InputError("--set '" + assignment + "': index " + std::to_string(index) + " outside '" + where + "' (size " +
                     std::to_string(arr->size()) + "; indices are 1-based)");
  return arr->get(index - 1);
}

}  // namespace

void apply_override(toml::table& root, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set '" + assignment + "': need key=value, e.g. law.dfmrac.gamma2=300");
  const std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
  if (std::count(path.begin(), path.end(), '.') >= kMaxNesting)
    throw InputError("--set '" + one_line(path.substr(0, 60)) + "...': a key more than " + std::to_string(kMaxNesting) +
                     " levels deep");
  // The value as TOML (numbers, arrays, booleans, quoted strings); otherwise a bare string.
  check_nesting("v = " + text, "--set " + one_line(path.substr(0, 60)));
  toml::table holder;
  try {
    holder = toml::parse("v = " + text);
  } catch (const toml::parse_error&) {
    holder = toml::table{};
  }
  if (text.find('\n') != std::string::npos || holder.size() != 1) holder = toml::table{{"v", text}};
  const toml::node& value = *holder.get("v");

  // Walk the dotted path, creating missing tables; the last key or element takes the value.
  toml::node* cur = &root;
  for (std::size_t start = 0;;) {
    const std::size_t dot = path.find('.', start);
    const PathSegment seg = parse_segment(path.substr(start, dot == std::string::npos ? dot : dot - start), assignment);
    toml::table* tbl = cur->as_table();
    if (!tbl) throw InputError("--set '" + assignment + "': '" + seg.key + "' is inside a value that is not a table");
    const bool last = dot == std::string::npos;
    if (last && seg.indices.empty()) {
      tbl->insert_or_assign(seg.key, value);
      return;
    }
    if (!tbl->contains(seg.key)) {
      if (!seg.indices.empty())
        throw InputError("--set '" + assignment + "': '" + seg.key + "' is not in the scenario");
      tbl->insert(seg.key, toml::table{});
    }
    cur = tbl->get(seg.key);
    std::string where = seg.key;
    for (std::size_t k = 0; k < seg.indices.size(); ++k) {
      toml::node* next = element(cur, seg.indices[k], where, assignment);
      if (last && k + 1 == seg.indices.size()) {
        toml::array* arr = cur->as_array();
        arr->replace(arr->cbegin() + static_cast<std::ptrdiff_t>(seg.indices[k] - 1), value);
        return;
      }
      where += "[" + std::to_string(seg.indices[k]) + "]";
      cur = next;
    }
    start = dot + 1;
  }
}

}  // namespace dfmrac::detail
