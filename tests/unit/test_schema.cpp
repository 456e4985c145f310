// The schema of the input files (src/dfmrac/config/schema.cpp): docs/schema.md is the program's output,
// and every key it lists is read. The readers take their allowed keys from the schema, so a key
// it lacks is refused by construction; what could still go wrong is a listed key that no reader
// reads (accepted, then silently ignored). Each test below sets one listed key to a value of the
// wrong type, {probe = 1}, in an otherwise valid file, and requires an InputError that names that
// key: a key that is accepted but never read gives no error and fails the test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "dfmrac/batch.hpp"
#include "dfmrac/config/schema.hpp"
#include "dfmrac/config/toml_reader.hpp"
#include "dfmrac/error.hpp"
#include "dfmrac/margin.hpp"
#include "dfmrac/scenario.hpp"
#include "dfmrac/study.hpp"
#include "dfmrac/tune.hpp"
#include "dfmrac/workflows/study_detail.hpp"
#include "dfmrac/workflows/tune/tune_detail.hpp"
#include "support/files.hpp"

namespace fs = std::filesystem;
using namespace dfmrac;

namespace {

const char* kProbe = "={probe = 1}";

// A two-state scenario that uses every scenario table (the nominal gains given, not designed).
const char* kFullScenario = R"(
[meta]
name = "every table"
description = "probe"
[plant]
A = [[0.0, 1.0], [-2.0, -0.5]]
B = [[0.0], [1.0]]
Br = [[0.0], [0.0]]
lambda = [1.0]
x0 = [0.0, 0.0]
d0 = [0.0, 0.0]
keep_states = [1, 2]
state_names = ["position", "speed"]
state_units = ["m", "m/s"]
input_names = ["force"]
[damage]
time_s = 0.5
A = [[0.0, 1.0], [-2.0, -0.4]]
B = [[0.0], [0.9]]
d0 = [0.0, 0.0]
severity = 1.0
[allocation]
G = [[1.0]]
[actuators]
channels = [{name = "force", bandwidth_rad_s = 100.0, rate_limit = 1e6, min = -100.0, max = 100.0, delay_s = 0.0}]
[uncertainty]
basis = "linear"
states = [1, 2]
weights = [[0.8], [-0.4]]
signal = {kind = "constant", amplitude = 1.0}
bias = [0.0]
unmatched = [0.0, 0.0]
unmatched_signal = {kind = "constant", amplitude = 1.0}
[reference]
Am = [[0.0, 1.0], [-4.0, -2.8]]
Bm = [[0.0], [4.0]]
signals = {kind = "square", amplitude = 1.0, period_s = 8.0}
xm0 = [0.0, 0.0]
closed_loop = false
[nominal]
K1 = [[-2.0, -2.3]]
K2 = [[4.0]]
[law]
kind = "dfmrac"
Q = [1.0, 1.0]
[law.mrac]
gamma = 1.0
modification = "none"
kappa = 0.0
w_hat0 = [[0.0], [0.0]]
[law.cl]
points = 5
min_spacing = 0.1
weight = 1.0
[law.l1]
gamma = 100.0
k = 10.0
theta_max = 2.0
sigma_max = 0.5
omega = [0.5, 2.0]
epsilon = 0.1
theta0 = [[0.0], [0.0]]
sigma0 = [0.0]
omega0 = [1.0]
[law.dfmrac]
omega1 = 0.5
gamma2 = 100.0
tau_s = 0.01
modification = "none"
kappa = 0.0
window_s = 0.01
w_hat_history = [[0.0], [0.0]]
[law.input]
enabled = true
phi = 0.5
gamma = 1.0
tau_s = 0.01
kappa = 0.0
[run]
duration_s = 1.0
step_s = 0.001
divergence_limit = 1e6
record_every_s = 0.01
tail_start_s = 0.5
settle_band = [0.1, 0.1]
)";

// A study and a tuning file that use every table of their kind (read against kFullScenario as s.toml).
const char* kStudyBase =
    "[study]\nname = \"g\"\ndescription = \"\"\nkind = \"simulation\"\nscenario = \"s.toml\"\nset = []\n"
    "outputs = [\"max_e\"]\nweights = [{kind = \"constant\"}]\n[[axis]]\nname = \"law.dfmrac.gamma2\"\n"
    "from = 10.0\nto = 20.0\ncount = 2\nscale = \"linear\"\n[worst_case]\nsegments = 2\nevaluations = 10\n"
    "[fit]\nwindow_s = 0.1\n";
const char* kTuneBase =
    "[tune]\nname = \"t\"\nalgorithm = \"LN_COBYLA\"\nlocal_algorithm = \"LN_BOBYQA\"\nevaluations = 5\n"
    "time_limit_s = 60.0\nseed = 1\nstarts = 1\ncombine = \"mean\"\nplot = \"\"\n[[variable]]\n"
    "key = \"law.dfmrac.gamma2\"\nlower = 10.0\nupper = 20.0\nscale = \"linear\"\nstart = 15.0\nmode = \"set\"\n"
    "round = \"none\"\n[[scenario]]\nfile = \"s.toml\"\nset = []\nweight = 1.0\n[cost]\ntrack_weight = 1.0\n"
    "tv_weight = 0.0\nudot_weight = 0.0\nlimit_weight = 0.0\ndivergence_floor = 1e6\nconstraint_penalty = 1e3\n"
    "states = [1]\n[[constraint]]\nkind = \"settling_time\"\nstates = [1]\nmax = 0.5\nband = 0.1\n[refine]\n"
    "iterations = 2\nfd_step = 1e-4\n";

std::string with(const std::string& text, const std::string& assignment) {
  toml::table t = detail::parse_toml(text, "base");
  detail::apply_override(t, assignment);
  std::ostringstream out;
  out << t;
  return out.str();
}

// The message of the InputError the reader throws, or "" when it accepts the text.
template <class Read>
std::string error_of(Read&& read) {
  try {
    read();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The dotted name a message uses for key k of table `table` ("actuators.channels[]" is entry 1, as every index a person
// reads).
std::string dotted(const std::string& table, const std::string& k) {
  std::string t = table;
  if (t.size() > 2 && t.compare(t.size() - 2, 2, "[]") == 0) t = t.substr(0, t.size() - 2) + "[1]";
  return t.empty() ? k : t + "." + k;
}

void expect_probe_named(const std::string& message, const std::string& key, const std::string& where) {
  EXPECT_NE(message.find(key), std::string::npos) << where << ": setting " << key << kProbe << " gave \"" << message
                                                  << "\" (an empty message: the key was accepted and not read)";
}

}  // namespace

TEST(Schema, DocsSchemaMdIsTheProgramsOutput) {
  std::ifstream in(std::string(DFMRAC_SOURCE_DIR) + "/docs/schema.md");
  ASSERT_TRUE(in) << "docs/schema.md is missing: build/dfmrac schema > docs/schema.md";
  std::stringstream doc;
  doc << in.rdbuf();
  EXPECT_TRUE(doc.str() == schema_markdown())
      << "docs/schema.md differs from the program: build/dfmrac schema > docs/schema.md";
}

TEST(Schema, EachKindIsItsOwnSectionAndAnUnknownKindIsAnInputError) {
  for (const std::string& f : schema_files()) {
    const std::string md = schema_markdown(f);
    EXPECT_EQ(md.rfind("\n# " + f + " files\n", 0), 0u) << f;
    std::size_t rows = 0, keys = 0;
    for (std::size_t at = md.find("\n| `"); at != std::string::npos; at = md.find("\n| `", at + 1)) ++rows;
    for (const SchemaTable& t : schema()) keys += t.file == f ? t.keys.size() : 0;
    EXPECT_EQ(rows, keys) << f << ": one row per key of its own tables";
  }
  const std::string msg = error_of([] { schema_markdown("scenarios"); });
  EXPECT_EQ(msg, "schema: unknown file kind 'scenarios' (allowed: scenario, study, tune or tuning, batch, margin)");
  EXPECT_EQ(schema_markdown("tuning"), schema_markdown("tune"));  // what the docs call it
  EXPECT_THROW(schema_keys("scenario", "no_such_table"), std::logic_error);
}

TEST(Schema, TheFullScenarioIsValidAndEveryScenarioKeyIsRead) {
  ASSERT_NO_THROW(parse_scenario(kFullScenario, "full"));
  // The designed alternative: K1 from nominal.lqr, Am and Bm from the closed loop.
  std::string lqr = std::regex_replace(kFullScenario, std::regex("Am = [^\n]*\nBm = [^\n]*\n"), "");
  lqr = std::regex_replace(lqr, std::regex("closed_loop = false"), "closed_loop = true");
  lqr = std::regex_replace(lqr, std::regex("K1 = [^\n]*\nK2 = [^\n]*\n"),
                           "lqr = {Q = [1.0, 1.0], R = [1.0], states = [1, 2]}\n");
  // An LQR gives K2 = 0: a reference feed-through keeps the closed-loop reference model moving.
  lqr = std::regex_replace(lqr, std::regex("Br = \\[\\[0.0\\], \\[0.0\\]\\]"), "Br = [[0.0], [1.0]]");
  ASSERT_NO_THROW(parse_scenario(lqr, "lqr"));
  int probed = 0;
  for (const SchemaTable& t : schema()) {
    if (t.file != "scenario") continue;
    for (const SchemaKey& k : t.keys) {
      std::string text, key = dotted(t.table, k.key);
      if (t.table.rfind("signal: ", 0) == 0) {
        const std::string kind = t.table.substr(8);
        const std::string values = kind == "piecewise" && k.key != "values" ? ", values = [1.0]" : "";
        const std::string field =
            k.key == "kind" ? "kind = {probe = 1}" : "kind = \"" + kind + "\", " + k.key + " = {probe = 1}";
        text = with(kFullScenario, "reference.signals={" + field + values + "}");
        key = "reference.signals." + k.key;
      } else if (t.table == "nominal.lqr") {
        text = with(lqr, "nominal.lqr." + k.key + kProbe);
      } else if (t.table == "uncertainty.rbf" || t.table == "uncertainty.polynomial") {
        // The basis's own table, read only with that basis (a valid table, then the probed key).
        const bool rbf = t.table == "uncertainty.rbf";
        std::string base = with(kFullScenario, rbf ? "uncertainty.basis=\"rbf\"" : "uncertainty.basis=\"polynomial\"");
        base = with(base, "uncertainty.weights=[[0.0]]");
        base = with(base, rbf ? "uncertainty.rbf={centres = [[0.0, 0.0]], width = 1.0}"
                              : "uncertainty.polynomial={degree = 1, constant = false}");
        if (rbf && k.key.rfind("grid_", 0) == 0)
          base =
              with(base,
                   "uncertainty.rbf={grid_min = [0.0, 0.0], grid_max = [1.0, 1.0], grid_points = [2, 2], width = 1.0}");
        if (!rbf && k.key == "exponents") base = with(base, "uncertainty.polynomial={exponents = [[1, 0]]}");
        text = with(base, key + kProbe);
      } else if (t.table.empty() && k.key == "parameters") {
        text = with(kFullScenario, "parameters=1");  // a table of numbers: {probe = 1} is a valid one
      } else if (t.table == "actuators.channels[]") {
        text = with(kFullScenario, "actuators.channels[1]." + k.key + kProbe);
      } else {
        text = with(t.table == "nominal" && k.key == "lqr" ? lqr : kFullScenario, key + kProbe);
      }
      expect_probe_named(error_of([&] { parse_scenario(text, "probe"); }), key, "scenario");
      ++probed;
    }
  }
  EXPECT_GT(probed, 90);  // every table above, not a filtered few
}

TEST(Schema, EveryStudyTuneBatchAndMarginKeyIsRead) {
  const test::TempDir dir("schema");
  dir.write("s.toml", kFullScenario);
  struct Kind {
    std::string file, base;
    std::function<void(const std::string&)> load;
  };
  const std::vector<Kind> kinds = {
      {"study", kStudyBase, [](const std::string& p) { load_study(p); }},
      {"tune", kTuneBase, [](const std::string& p) { load_tune(p); }},
      {"batch",
       "[batch]\nname = \"b\"\ndescription = \"\"\nplot = \"\"\nstates = [1]\nlimits = true\n[[run]]\nname = \"a\"\n"
       "scenario = \"s.toml\"\nset = []\ncaption = \"a\"\n",
       [](const std::string& p) { load_batch(p); }},
      {"margin",
       "[margin]\nname = \"m\"\nmax_delay_s = 0.1\ntolerance = 1.0\nstates = [1]\nchannels = [1]\n[[run]]\n"
       "name = \"a\"\nscenario = \"s.toml\"\nset = []\ncaption = \"a\"\n",
       [](const std::string& p) { load_margin_study(p); }},
  };
  for (const Kind& kd : kinds) {
    ASSERT_NO_THROW(kd.load(dir.write(kd.file + ".toml", kd.base))) << kd.file;
    int probed = 0;
    for (const SchemaTable& t : schema()) {
      // [sampling] and the distributions excludes [[axis]]: EverySampledDistributionKeyIsRead.
      if (t.file != kd.file || t.table == "sampling" || t.table.rfind("variable: ", 0) == 0) continue;
      for (const SchemaKey& k : t.keys) {
        const std::string key = dotted(t.table, k.key);
        std::string base = kd.base;
        if (key == "axis[1].values")  // values or from/to/count/scale, not both
          base = std::regex_replace(base, std::regex("from = 10.0\nto = 20.0\ncount = 2\nscale = \"linear\"\n"),
                                    "values = [10.0, 20.0]\n");
        const std::string path = dir.write(kd.file + "_probe.toml", with(base, key + kProbe));
        expect_probe_named(error_of([&] { kd.load(path); }), key, kd.file);
        ++probed;
      }
    }
    EXPECT_GT(probed, 8) << kd.file;
  }
}

TEST(Schema, EverySampledDistributionKeyIsRead) {
  const test::TempDir dir("schema");
  dir.write("s.toml", kFullScenario);
  const std::map<std::string, std::string> params = {
      {"uniform", "low = 10.0; high = 20.0"},
      {"normal", "mean = 15.0; sd = 1.0"},
      {"lognormal", "log_mean = 2.7; log_sd = 0.1"},
      {"truncated_normal", "mean = 15.0; sd = 1.0; low = 10.0; high = 20.0"},
      {"discrete", "values = [10.0, 20.0]; weights = [1.0, 1.0]"}};
  const std::string head =
      "[study]\nkind = \"simulation\"\nscenario = \"s.toml\"\noutputs = [\"max_e\"]\n"
      "[sampling]\nmethod = \"monte_carlo\"\ncount = 2\nseed = 1\nat_most = {max_e = 1.0}\n";
  int probed = 0;
  for (const auto& [name, p] : params) {
    const std::string base = head + "[[variable]]\nname = \"law.dfmrac.gamma2\"\ndistribution = \"" + name + "\"\n" +
                             std::regex_replace(p, std::regex("; "), "\n") + "\n";
    ASSERT_NO_THROW(load_study(dir.write("v.toml", base))) << name;
    for (const std::string& k : schema_keys("study", "variable: " + name)) {
      const std::string path = dir.write("v_probe.toml", with(base, "variable[1]." + k + kProbe));
      expect_probe_named(error_of([&] { load_study(path); }), "variable[1]." + k, name);
      ++probed;
    }
  }
  for (const std::string& k : schema_keys("study", "sampling")) {
    const std::string base = head +
                             "[[variable]]\nname = \"law.dfmrac.gamma2\"\ndistribution = \"uniform\"\n"
                             "low = 10.0\nhigh = 20.0\n";
    const std::string path = dir.write("v_probe.toml", with(base, "sampling." + k + kProbe));
    expect_probe_named(error_of([&] { load_study(path); }), "sampling." + k, "sampling");
    ++probed;
  }
  EXPECT_EQ(probed, 4 + 4 + 4 + 6 + 4 + 4);  // five distributions (name, distribution, parameters), [sampling]
}

// A resume continues the same work or refuses: the fingerprint of a study or a tuning run changes
// when any key the schema lists for its file, or for the scenario it reaches, changes, with the
// documented exceptions (tune.evaluations and tune.time_limit_s, which a resume may raise). The key
// list comes from the schema, so a key added later is covered without editing this test.
TEST(Schema, EveryKeyOfAResumedFileOrItsScenarioEntersTheFingerprint) {
  // Where a key of a table is set: kind tables ("signal: sine") inside a table that has them.
  auto path_of = [](const std::string& file, const std::string& table, const std::string& key) {
    const std::size_t colon = table.find(": ");
    if (colon == std::string::npos) return dotted(table, key);
    const std::string kind = table.substr(0, colon);
    return (kind == "signal" ? std::string("uncertainty.signal") : file == "study" ? "variable[1]" : kind) + "." + key;
  };
  const std::string study_base = with(kStudyBase, "variable=[{name = \"law.dfmrac.omega1\"}]");
  auto study_print = [](const std::string& study, const std::string& scenario) {
    StudySpec spec;
    spec.path = "s_study.toml";
    spec.text = study;
    spec.scenario_path = "s.toml";
    spec.scenario_text = scenario;
    return study_fingerprint(spec).json();
  };
  auto tune_print = [](const std::string& tune, const std::string& scenario) {
    TuneSpec spec;
    spec.path = "t.toml";
    spec.text = tune;
    spec.scenarios.resize(1);
    spec.scenarios[0].path = "s.toml";
    spec.scenarios[0].text = scenario;
    return tune_fingerprint(spec).json();
  };
  const std::string study0 = study_print(study_base, kFullScenario), tune0 = tune_print(kTuneBase, kFullScenario);
  int probed = 0;
  for (const SchemaTable& t : schema()) {
    for (const SchemaKey& k : t.keys) {
      const std::string key = path_of(t.file, t.table, k.key), set = key + kProbe;
      if (t.file == "scenario") {
        EXPECT_NE(study_print(study_base, with(kFullScenario, set)), study0) << "scenario key " << key;
        EXPECT_NE(tune_print(kTuneBase, with(kFullScenario, set)), tune0) << "scenario key " << key;
      } else if (t.file == "study") {
        EXPECT_NE(study_print(with(study_base, set), kFullScenario), study0) << "study key " << key;
      } else if (t.file == "tune") {
        const bool budget = key == "tune.evaluations" || key == "tune.time_limit_s";
        EXPECT_EQ(tune_print(with(kTuneBase, set), kFullScenario) == tune0, budget) << "tuning key " << key;
      } else {
        continue;  // batches and margin studies are not resumed
      }
      ++probed;
    }
  }
  EXPECT_GT(probed, 200);  // every key of three kinds, not a filtered few
}
