// Result files: whole or not at all, the documented columns, provenance.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/output/io.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace fs = std::filesystem;

namespace dfmrac {
namespace {

fs::path fresh_dir(const std::string& tag) {
  const fs::path d = fs::temp_directory_path() / ("dfmrac_test_" + tag + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

TEST(Io, TrajectoryHasTheDocumentedColumns) {
  const Problem p = test::load("vi_c.toml");
  const std::string csv = trajectory_csv(p, simulate(p));
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "t,r_1,x_1,xm_1,e_1,u_1,what_1_1,w_1_1,dhat_1");
  const Problem b = test::load("vi_b.toml");
  const std::string csvb = trajectory_csv(b, simulate(b));
  EXPECT_EQ(csvb.substr(0, csvb.find('\n')),
            "t,r_1,x_1,x_2,xm_1,xm_2,e_1,e_2,u_1,what_1_1,what_2_1,what_3_1,w_1_1,w_2_1,w_3_1");
  // 20 s recorded every 0.01 s: header + 2001 rows
  EXPECT_EQ(std::count(csvb.begin(), csvb.end(), '\n'), 2002);
}

TEST(Io, WritesBothFilesAndLeavesNoTemporaries) {
  const fs::path d = fresh_dir("write");
  const Problem p = test::load("vi_a_square.toml");
  write_simulation(d.string(), p, simulate(p), "vi_a_square.toml", {"law.dfmrac.gamma2=200"});
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"summary.json", "trajectory.csv"}));
  std::ifstream is(d / "summary.json");
  const std::string json((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"git_commit\""), std::string::npos);
  EXPECT_NE(json.find("law.dfmrac.gamma2=200"), std::string::npos);
  fs::remove_all(d);
}

TEST(Io, UncommittedFilesAreRemoved) {
  const fs::path d = fresh_dir("abort");
  fs::create_directories(d);
  {
    AtomicFiles files;
    files.stage((d / "a.csv").string(), "1,2\n");
    // destroyed without commit, as when a later file fails or an exception unwinds
  }
  EXPECT_TRUE(fs::is_empty(d));
  fs::remove_all(d);
}

TEST(Io, UnwritableFolderIsAnIoErrorNamingIt) {
  // A folder under a regular file cannot be created by anyone, root included.
  const fs::path f = fresh_dir("file");
  std::ofstream(f.string()) << "x";
  try {
    ensure_writable_dir((f / "sub").string());
    ADD_FAILURE() << "no IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find((f / "sub").string()), std::string::npos);
  }
  fs::remove(f);
}

// best.toml's numbers (issue 31): each float the shortest text that reads back to its double, a
// whole float keeps its ".0", integers, strings (with a quote and digits inside) and keys as they
// were, and the text parses back to the same table.
TEST(Io, TomlTextWritesTheShortestFloats) {
  toml::table t{{"tau_s", 0.007}, {"x0", toml::array{-2.8, 10.0, 1e-300, 0.1 + 0.2}}, {"n", 3}};
  t.insert("name", "a \"0.0070000000000000001\" b");
  t.insert("law", toml::table{{"gamma2", 19.999999999999996}, {"omega1", 0.0}});
  const std::string text = detail::toml_text(t);
  EXPECT_NE(text.find("tau_s = 0.007\n"), std::string::npos) << text;
  EXPECT_NE(text.find("x0 = [\n    -2.8,\n    10.0,\n    1e-300,\n    0.30000000000000004\n]"), std::string::npos)
      << text;
  EXPECT_NE(text.find("n = 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("gamma2 = 19.999999999999996"), std::string::npos) << text;
  EXPECT_NE(text.find("omega1 = 0.0"), std::string::npos) << text;
  EXPECT_NE(text.find("name = 'a \"0.0070000000000000001\" b'"), std::string::npos) << text;
  const toml::table back = detail::parse_toml(text, "round trip");
  EXPECT_EQ(back, t);
}

}  // namespace
}  // namespace dfmrac
