#include "dfmrac/config/input_files.hpp"

#include <sys/stat.h>

#include <map>
#include <mutex>
#include <utility>

namespace dfmrac {

namespace {
struct Record {
  std::mutex mutex;
  int depth = 0;
  std::map<std::pair<dev_t, ino_t>, std::string> files;
};

Record& record() {
  static Record r;
  return r;
}
}  // namespace

InputScope::InputScope() {
  Record& r = record();
  const std::lock_guard<std::mutex> lock(r.mutex);
  if (r.depth++ == 0) r.files.clear();
}

InputScope::~InputScope() {
  Record& r = record();
  const std::lock_guard<std::mutex> lock(r.mutex);
  if (--r.depth == 0) r.files.clear();
}

void record_input_file(dev_t device, ino_t inode, const std::string& path) {
  Record& r = record();
  const std::lock_guard<std::mutex> lock(r.mutex);
  if (r.depth > 0) r.files.emplace(std::make_pair(device, inode), path);
}

void record_input_path(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) record_input_file(st.st_dev, st.st_ino, path);
}

std::string input_file_at(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return "";
  Record& r = record();
  const std::lock_guard<std::mutex> lock(r.mutex);
  const auto it = r.files.find({st.st_dev, st.st_ino});
  return it == r.files.end() ? "" : it->second;
}

}  // namespace dfmrac
