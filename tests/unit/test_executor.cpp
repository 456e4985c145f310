// The executor (executor.hpp): items packed and unpacked exactly; the local executor emits every
// item once, in index order, in chunks, and stops at the first item an interrupt left undone; a
// request's items see its bytes.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "dfmrac/executor.hpp"

namespace {

TEST(Executor, PackedStringsRoundTripExactly) {
  const std::vector<std::string> parts = {"", "a", std::string("\0\n,\"", 4), std::string(70000, 'x'), ""};
  const std::string bytes = dfmrac::pack_strings(parts);
  EXPECT_EQ(bytes.size(), 5 * 8 + 1 + 4 + 70000u);
  EXPECT_EQ(dfmrac::unpack_strings(bytes), parts);
  EXPECT_TRUE(dfmrac::unpack_strings("").empty());
}

TEST(Executor, CutOrForeignBytesAreRefused) {
  const std::string bytes = dfmrac::pack_strings({"abc", "defg"});
  for (std::size_t cut = 1; cut < bytes.size(); ++cut) {
    if (cut == 8 + 3) continue;  // a whole first part: a valid packing of {"abc"}
    EXPECT_THROW(dfmrac::unpack_strings(bytes.substr(0, cut)), std::invalid_argument) << "cut at " << cut;
  }
  EXPECT_EQ(dfmrac::unpack_strings(bytes.substr(0, 11)), std::vector<std::string>{"abc"});
}

TEST(Executor, LocalEmitsEveryItemOnceInOrder) {
  std::vector<long> firsts;
  std::vector<std::string> seen;
  const long n = dfmrac::local_executor().run(
      "", 3, 40, 7, [](long i) { return std::to_string(i * i); },
      [&](long first, std::vector<std::string>& items) {
        firsts.push_back(first);
        seen.insert(seen.end(), items.begin(), items.end());
      });
  EXPECT_EQ(n, 37);
  EXPECT_EQ(firsts, (std::vector<long>{3, 10, 17, 24, 31, 38}));
  ASSERT_EQ(seen.size(), 37u);
  for (long i = 3; i < 40; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i - 3)], std::to_string(i * i));
}

TEST(Executor, LocalStopsAtTheFirstItemNotComputed) {
  // Item 12 "was interrupted": items 10 and 11 of its chunk are emitted, nothing after it.
  long last = -1, emitted = 0;
  const long n = dfmrac::local_executor().run(
      "", 0, 100, 5, [](long i) { return i == 12 ? std::string() : std::to_string(i); },
      [&](long first, std::vector<std::string>& items) {
        EXPECT_EQ(first, last + 1);
        last = first + static_cast<long>(items.size()) - 1;
        emitted += static_cast<long>(items.size());
      });
  EXPECT_EQ(n, 12);
  EXPECT_EQ(emitted, 12);
  EXPECT_EQ(last, 11);
}

TEST(Executor, LocalRequestHandsEveryItemItsRequestBytes) {
  // Two requests in a row (as a tuning run makes them): each item sees its own request's bytes,
  // and the items come back once each, in index order.
  const dfmrac::Executor& ex = dfmrac::local_executor();
  EXPECT_EQ(ex.processes(), 1);
  for (const std::string& req : {std::string("ab"), std::string("\0x", 2)}) {
    std::vector<std::string> seen;
    const long n = ex.request(
        "", req, 9, 4, [](const std::string& r, long i) { return r + std::to_string(i); },
        [&](long first, std::vector<std::string>& items) {
          EXPECT_EQ(first, static_cast<long>(seen.size()));
          seen.insert(seen.end(), items.begin(), items.end());
        });
    EXPECT_EQ(n, 9);
    ASSERT_EQ(seen.size(), 9u);
    for (long i = 0; i < 9; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], req + std::to_string(i));
  }
  // With no other process there is nothing to serve: serve() returns without computing an item.
  ex.serve("", [](const std::string&, long) -> std::string { throw std::logic_error("served an item"); });
}

}  // namespace
