#include "dfmrac/executor.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace dfmrac {

std::string pack_strings(const std::vector<std::string>& parts) {
  std::string out;
  for (const std::string& p : parts) {
    const auto n = static_cast<std::uint64_t>(p.size());
    out.append(reinterpret_cast<const char*>(&n), sizeof n);
    out += p;
  }
  return out;
}

std::vector<std::string> unpack_strings(const std::string& bytes) {
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    std::uint64_t n = 0;
    if (bytes.size() - pos < sizeof n) throw std::invalid_argument("unpack_strings: a cut length");
    std::memcpy(&n, bytes.data() + pos, sizeof n);
    pos += sizeof n;
    if (n > bytes.size() - pos) throw std::invalid_argument("unpack_strings: a part longer than the bytes left");
    parts.emplace_back(bytes, pos, static_cast<std::size_t>(n));
    pos += static_cast<std::size_t>(n);
  }
  return parts;
}

std::vector<std::string> compute_chunk(long first, long n, const Executor::Item& item) {
  std::vector<std::string> items(static_cast<std::size_t>(n));
#pragma omp parallel for schedule(dynamic, 1) if (n > 1)  // one item: no team to spin beside it
  for (long i = 0; i < n; ++i) items[static_cast<std::size_t>(i)] = item(first + i);
  return items;
}

long Executor::run(const std::string& /*inputs: one process reads them once*/, long begin, long end, long chunk,
                   const Item& item, const Emit& emit) const {
  long emitted = 0;
  for (long b = begin; b < end; b += chunk) {
    std::vector<std::string> items = compute_chunk(b, std::min(chunk, end - b), item);
    const auto gap = std::find(items.begin(), items.end(), std::string());
    const bool whole = gap == items.end();
    items.erase(gap, items.end());
    emitted += static_cast<long>(items.size());
    if (!items.empty()) emit(b, items);
    if (!whole) break;
  }
  return emitted;
}

long Executor::request(const std::string& inputs, const std::string& request, long n, long chunk,
                       const RequestItem& item, const Emit& emit) const {
  return run(
      inputs, 0, n, chunk, [&](long i) { return item(request, i); }, emit);
}

const Executor& local_executor() {
  static const Executor local;
  return local;
}

}  // namespace dfmrac
