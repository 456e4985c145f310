#include "dfmrac/output/fingerprint.hpp"

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/version.hpp"

namespace fs = std::filesystem;

namespace dfmrac {

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = digits[v & 0xf];
  return s;
}

void Fingerprint::add(const std::string& what, const std::string& bytes) {
  parts_.emplace_back(what, hex64(fnv1a64(bytes)));
}

namespace {
// Every {file = "..."} table under `n`, resolved against `base`.
// (as written, resolved path) pairs.
void data_files(const toml::node& n, const fs::path& base, std::vector<std::pair<std::string, std::string>>& out) {
  if (const toml::table* t = n.as_table()) {
    if (t->size() == 1 && t->contains("file") && t->get("file")->is_string()) {
      const std::string rel = t->get("file")->as_string()->get();
      out.emplace_back(rel, !rel.empty() && rel[0] == '/' ? rel : (base / rel).string());
      return;
    }
    for (auto&& [k, v] : *t) data_files(v, base, out);
  } else if (const toml::array* a = n.as_array()) {
    for (const auto& v : *a) data_files(v, base, out);
  }
}
}  // namespace

void Fingerprint::add_toml(const std::string& what, const std::string& text, const std::string& source,
                           const std::vector<std::string>& overrides, bool with_data_files) {
  toml::table t = detail::parse_toml(text, source);
  for (const auto& o : overrides) detail::apply_override(t, o);
  std::ostringstream os;
  os << toml::toml_formatter{t};
  add(what, os.str());
  if (!with_data_files) return;
  std::vector<std::pair<std::string, std::string>> files;
  data_files(t, fs::path(source).parent_path(), files);
  for (const auto& [rel, path] : files)
    add(what + ": data file '" + rel + "'", detail::read_input_file(path, "data file '" + path + "'"));
}

void Fingerprint::add_program() { parts_.emplace_back("program", std::string(kVersion) + " " + kGitCommit); }

std::string Fingerprint::json() const {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const auto& [k, v] : parts_) j[k] = v;
  return j.dump();
}

bool Fingerprint::parse(const std::string& line, Fingerprint& out) {
  const nlohmann::ordered_json j = nlohmann::ordered_json::parse(line, nullptr, false);
  if (!j.is_object() || j.empty()) return false;
  out.parts_.clear();
  for (const auto& [k, v] : j.items()) {
    if (!v.is_string()) return false;
    out.parts_.emplace_back(k, v.get<std::string>());
  }
  return true;
}

std::string Fingerprint::difference(const Fingerprint& before) const {
  auto find = [](const std::vector<std::pair<std::string, std::string>>& parts, const std::string& what) {
    return std::find_if(parts.begin(), parts.end(), [&what](const auto& p) { return p.first == what; });
  };
  for (const auto& part : parts_) {
    const auto it = find(before.parts_, part.first);
    if (it == before.parts_.end()) return part.first + " is new";
    if (it->second != part.second)
      return part.first == "program" ? "the program changed (" + it->second + " -> " + part.second + ")"
                                     : part.first + " changed";
  }
  for (const auto& part : before.parts_)
    if (find(parts_, part.first) == parts_.end()) return part.first + " is no longer used";
  return "";
}

}  // namespace dfmrac

namespace dfmrac {

std::string stream_head(const Fingerprint& f) { return kStreamTag + f.json() + "\n"; }

std::string checked_row(const std::string& line) {
  const std::string body = line.substr(0, line.size() - 1);
  return body + ",#" + hex64(fnv1a64(body)) + "\n";
}

void require_same_inputs(const Fingerprint& now, const Fingerprint& before, const std::string& prefix) {
  const std::string changed = now.difference(before);
  if (!changed.empty()) throw InputError(prefix + ": " + changed + " since it was started; rerun without --resume");
}

std::size_t check_stream_head(const std::string& text, const Fingerprint& now, const std::string& prefix) {
  const std::size_t tag = std::strlen(kStreamTag), eol = text.find('\n');
  Fingerprint before;
  if (text.rfind(kStreamTag, 0) != 0 || eol == std::string::npos ||
      !Fingerprint::parse(text.substr(tag, eol - tag), before))
    throw InputError(prefix + ": its first line is not a dfmrac fingerprint (not a resumable stream, or damaged)");
  require_same_inputs(now, before, prefix);
  return eol + 1;
}

bool unchecked_row(const std::string& stream_line, std::string& row) {
  const std::size_t mark = stream_line.rfind(",#");
  if (mark == std::string::npos ||
      stream_line.compare(mark + 2, std::string::npos, hex64(fnv1a64(stream_line.substr(0, mark)))) != 0)
    return false;
  row = stream_line.substr(0, mark);
  return true;
}

}  // namespace dfmrac
