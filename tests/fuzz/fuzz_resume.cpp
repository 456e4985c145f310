// Fuzz target: resuming from a damaged stream. The first byte picks a small bounds study's
// OUT.partial (even) or a small tuning run's history.csv.partial (odd); the rest is a list of edits
// (4 bytes each: truncate, flip a bit, swap a row with the next) applied to the real stream. The
// resume must either refuse (InputError) or end with the very bytes of an uninterrupted run.
// Edits rather than raw streams, so the seeds stay valid when the program (and with it the
// fingerprint) changes.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "dfmrac/output/fingerprint.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"
#include "fuzz_check.hpp"

namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream is(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(is)), std::istreambuf_iterator<char>());
}

// The stream an uninterrupted run writes from its final CSV: fingerprint line, header, checked rows.
std::string stream_of(const dfmrac::Fingerprint& fp, const std::string& csv) {
  const std::size_t header_end = csv.find('\n') + 1;
  std::string s = dfmrac::stream_head(fp) + csv.substr(0, header_end);
  for (std::size_t p = header_end; p < csv.size(); p = csv.find('\n', p) + 1)
    s += dfmrac::checked_row(csv.substr(p, csv.find('\n', p) - p + 1));
  return s;
}

struct Fixture {
  fs::path dir = fs::temp_directory_path() / ("dfmrac_fuzz_resume_" + std::to_string(::getpid()));
  dfmrac::StudySpec spec;
  std::string full_csv, stream;
  dfmrac::TuneSpec tune;
  std::string full_history, full_best, tune_stream;
  Fixture() {
    fs::create_directories(dir);
    const std::string scenario = std::string(DFMRAC_SOURCE_DIR) + "/studies/scenarios/vi_a_square.toml";
    tune = dfmrac::parse_tune(
        "[tune]\nevaluations = 6\n[[variable]]\nkey = \"law.dfmrac.gamma2\"\nlower = 50.0\n"
        "upper = 400.0\n[[scenario]]\nfile = \"" +
            scenario + "\"\nset = [\"run.duration_s=0.2\"]\n",
        (dir / "t.toml").string());
    dfmrac::TuneRunOptions to;
    to.threads = 1;
    to.progress = false;
    dfmrac::run_tune(tune, (dir / "tfull").string(), to);
    full_history = slurp(dir / "tfull" / "history.csv");
    full_best = slurp(dir / "tfull" / "best.toml");
    tune_stream = stream_of(dfmrac::tune_fingerprint(tune), full_history);  // one start: stream order
    const std::string text =
        "[study]\nkind = \"bounds\"\nscenario = \"" + std::string(DFMRAC_SOURCE_DIR) +
        "/studies/scenarios/vi_a_square.toml\"\n[[axis]]\nname = \"gamma1\"\nvalues = [0.3, 0.5, 0.7]\n"
        "[[axis]]\nname = \"alpha_frac\"\nvalues = [0.2, 0.5, 0.8]\n";
    spec = dfmrac::parse_study(text, (dir / "s.toml").string());
    dfmrac::StudyRunOptions o;
    o.threads = 1;
    o.progress = false;
    dfmrac::run_study(spec, (dir / "full.csv").string(), o);
    full_csv = slurp(dir / "full.csv");
    stream = stream_of(dfmrac::study_fingerprint(spec), full_csv);
  }
  ~Fixture() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

std::string edited(std::string s, const std::uint8_t* data, std::size_t size) {
  for (std::size_t i = 0; i + 4 <= size && !s.empty(); i += 4) {
    const std::size_t at = ((static_cast<std::size_t>(data[i + 1]) << 8) | data[i + 2]) % s.size();
    switch (data[i] % 3) {
      case 0:
        s.resize(at);
        break;
      case 1:
        s[at] = static_cast<char>(s[at] ^ (1 << (data[i + 3] % 8)));
        break;
      default: {  // swap the line holding `at` with the next one
        const std::size_t b = s.rfind('\n', at) == std::string::npos ? 0 : s.rfind('\n', at) + 1;
        const std::size_t e = s.find('\n', at);
        if (e == std::string::npos || e + 1 >= s.size()) break;
        const std::size_t e2 = s.find('\n', e + 1);
        if (e2 == std::string::npos) break;
        s = s.substr(0, b) + s.substr(e + 1, e2 - e) + s.substr(b, e + 1 - b) + s.substr(e2 + 1);
      }
    }
  }
  return s;
}

void fail(const char* what) {
  std::fprintf(stderr, "fuzz_resume: the resumed %s differs from the uninterrupted one\n", what);
  std::abort();
}

void resume_study(Fixture& fx, const std::uint8_t* data, std::size_t size) {
  const fs::path out = fx.dir / "out.csv";
  std::error_code ec;
  fs::remove(out, ec);
  fs::remove(out.string() + ".json", ec);
  std::ofstream(out.string() + ".partial", std::ios::binary) << edited(fx.stream, data, size);
  dfmrac::StudyRunOptions o;
  o.threads = 1;
  o.progress = false;
  o.resume = true;
  bool refused = true;
  dfmrac::fuzz::expect_clean([&] {
    dfmrac::run_study(fx.spec, out.string(), o);
    refused = false;
  });
  if (!refused && slurp(out) != fx.full_csv) fail("study");
  fs::remove(out.string() + ".partial", ec);
}

void resume_tune(Fixture& fx, const std::uint8_t* data, std::size_t size) {
  const fs::path out = fx.dir / "tout";
  std::error_code ec;
  fs::remove_all(out, ec);
  fs::create_directories(out);
  std::ofstream(out / "history.csv.partial", std::ios::binary) << edited(fx.tune_stream, data, size);
  dfmrac::TuneRunOptions o;
  o.threads = 1;
  o.progress = false;
  o.resume = true;
  bool refused = true;
  dfmrac::fuzz::expect_clean([&] {
    dfmrac::run_tune(fx.tune, out.string(), o);
    refused = false;
  });
  if (!refused && (slurp(out / "history.csv") != fx.full_history || slurp(out / "best.toml") != fx.full_best))
    fail("tuning run");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static Fixture fx;
  if (size == 0) {
    resume_study(fx, data, 0);
    resume_tune(fx, data, 0);
  } else if (data[0] % 2 == 0) {
    resume_study(fx, data + 1, size - 1);
  } else {
    resume_tune(fx, data + 1, size - 1);
  }
  return 0;
}
