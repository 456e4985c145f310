// The lane kernel (src/dfmrac/sim/lanes.hpp, docs/testing.md "Lanes") against the scalar kernel: the
// same bytes for every member of a group, whatever its neighbours do (diverge early, end sooner),
// for every instruction set this CPU has; simulate_all() against simulate(); the step loop allocates
// nothing; DFMRAC_LANES refuses what it cannot do.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "dfmrac/error.hpp"
#include "dfmrac/sim/kernel_sizes.hpp"
#include "dfmrac/sim/lanes.hpp"
#include "dfmrac/sim/step_response.hpp"
#include "dfmrac/simulator.hpp"
#include "support/test_util.hpp"

namespace {
std::atomic<bool> g_armed{false};
std::atomic<long> g_news{0};
void* counted(std::size_t n, std::size_t align) {
  if (g_armed.load(std::memory_order_relaxed)) g_news.fetch_add(1, std::memory_order_relaxed);
  void* p = align > alignof(std::max_align_t) ? std::aligned_alloc(align, (n + align - 1) / align * align)
                                              : std::malloc(n ? n : 1);
  if (!p) throw std::bad_alloc();
  return p;
}
}  // namespace

// Every form of operator new and delete, so that each allocation and its release meet in this file's
// pair (under AddressSanitizer, a form left out would be its operator new, freed here: a mismatch).
void* operator new(std::size_t n) { return counted(n, 0); }
void* operator new[](std::size_t n) { return counted(n, 0); }
void* operator new(std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted(n, static_cast<std::size_t>(a)); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return counted(n, 0);
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  try {
    return counted(n, static_cast<std::size_t>(a));
  } catch (const std::bad_alloc&) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t& t) noexcept {
  return operator new(n, a, t);
}
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"  // the operators new above are malloc
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace dfmrac {
namespace {

using detail::LaneIsa;

// The scalar kernel's run (simulator.cpp's dispatch, before its finish()).
SimulationResult scalar(const Problem& p, long every = 0) {
  SimulationResult res;
  auto fixed = [&](auto d) { res = detail::run_sized<decltype(d)>(p, every); };
  const bool found =
      detail::with_fixed_size(p.n(), p.m(), p.s(), p.rdim(), p.q(), detail::kernel_terms(p).parts(), fixed);
  EXPECT_TRUE(found);
  return res;
}

// The instruction sets this CPU and build have, besides scalar.
std::vector<LaneIsa> wide_isas() {
  std::vector<LaneIsa> out;
  const LaneIsa cpu = detail::lane_isa_of_cpu();
  if (static_cast<int>(cpu) >= static_cast<int>(LaneIsa::kAvx2)) out.push_back(LaneIsa::kAvx2);
  if (cpu == LaneIsa::kAvx512) out.push_back(LaneIsa::kAvx512);
  return out;
}

bool same_bits(double a, double b) {
  std::uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  return x == y;
}
bool same_bits(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i)
    if (!same_bits(a.data()[i], b.data()[i])) return false;
  return true;
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         std::equal(a.begin(), a.end(), b.begin(), [](double x, double y) { return same_bits(x, y); });
}

// Every field of two results, bit for bit.
void expect_identical(const SimulationResult& a, const SimulationResult& b, const std::string& what) {
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.message, b.message) << what;
  EXPECT_TRUE(same_bits(a.t_end, b.t_end)) << what;
  EXPECT_EQ(a.steps, b.steps) << what;
  const Metrics &m = a.metrics, &n = b.metrics;
  const double ms[] = {m.max_e,
                       m.rms_e,
                       m.max_e_last_half,
                       m.max_u,
                       m.tv_u,
                       m.udot2,
                       m.max_e_tail,
                       m.max_w_tilde_tail,
                       m.rms_w_tilde_tail,
                       m.rms_w_tail,
                       m.max_residual_tail,
                       m.rms_residual_tail,
                       m.limit_time_s};
  const double ns[] = {n.max_e,
                       n.rms_e,
                       n.max_e_last_half,
                       n.max_u,
                       n.tv_u,
                       n.udot2,
                       n.max_e_tail,
                       n.max_w_tilde_tail,
                       n.rms_w_tilde_tail,
                       n.rms_w_tail,
                       n.max_residual_tail,
                       n.rms_residual_tail,
                       n.limit_time_s};
  for (std::size_t i = 0; i < sizeof ms / sizeof ms[0]; ++i)
    EXPECT_TRUE(same_bits(ms[i], ns[i])) << what << ": scalar metric " << i << " " << ms[i] << " vs " << ns[i];
  for (const auto& [x, y] : {std::pair{&m.max_abs_e, &n.max_abs_e},
                             {&m.ise, &n.ise},
                             {&m.max_abs_x, &n.max_abs_x},
                             {&m.max_abs_xm, &n.max_abs_xm},
                             {&m.settle_time_s, &n.settle_time_s},
                             {&m.limit_time_by_channel_s, &n.limit_time_by_channel_s},
                             {&m.step_overshoot_pct, &n.step_overshoot_pct},
                             {&m.step_rise_time_s, &n.step_rise_time_s},
                             {&m.step_settling_time_s, &n.step_settling_time_s},
                             {&m.step_peak_time_s, &n.step_peak_time_s}})
    EXPECT_TRUE(same_bits(Eigen::MatrixXd(*x), Eigen::MatrixXd(*y))) << what << ": a per-state metric";
  EXPECT_EQ(m.step_response_reason, n.step_response_reason) << what;
  EXPECT_TRUE(same_bits(a.t, b.t)) << what << ": t";
  for (const auto& [x, y] : {std::pair{&a.r, &b.r},
                             {&a.x, &b.x},
                             {&a.xm, &b.xm},
                             {&a.u, &b.u},
                             {&a.act, &b.act},
                             {&a.w_hat, &b.w_hat},
                             {&a.w_true, &b.w_true},
                             {&a.d_hat, &b.d_hat}})
    EXPECT_TRUE(same_bits(*x, *y)) << what << ": a sample matrix";
  EXPECT_TRUE(same_bits(a.udot2, b.udot2) && same_bits(a.tv_u, b.tv_u) && same_bits(a.limit_s, b.limit_s)) << what;
}

// VI.A members with numbers of their own: gains, tau, the plant, x0, the signals, the durations, the
// record interval, the settle band and the tail.
std::vector<Problem> members(const std::string& law) {
  const std::vector<std::vector<std::string>> sets = {
      {},
      {"law.dfmrac.gamma2=50", "law.dfmrac.tau_s=0.004", "plant.A=[[-0.7]]"},
      {"law.dfmrac.gamma2=900", "law.dfmrac.tau_s=0.03", "law.dfmrac.omega1=0.9", "plant.x0=[0.4]"},
      {"plant.B=[[1.6]]", "uncertainty.signal.amplitude=1.7", "run.duration_s=7.5"},
      {"reference.signals.period_s=4", "run.record_every_s=0.01", "run.settle_band=[0.05]"},
      {"uncertainty.signal.f1_rad_s=12", "run.tail_start_s=3", "law.mrac.gamma=400"},
      {"law.dfmrac.gamma2=20", "law.dfmrac.tau_s=0.002", "run.duration_s=3.2", "law.dfmrac.omega1=0.2"},
      {"reference.signals.amplitude=-0.5", "plant.A=[[-1.3]]", "law.mrac.gamma=40"},
      {"law.dfmrac.gamma2=300", "run.duration_s=11"},
  };
  std::vector<Problem> out;
  for (auto s : sets) {
    s.push_back("law.kind=" + law);
    out.push_back(test::load("vi_a_chirp.toml", s));
  }
  return out;
}

std::vector<const Problem*> pointers(const std::vector<Problem>& ps) {
  std::vector<const Problem*> out;
  for (const Problem& p : ps) out.push_back(&p);
  return out;
}

TEST(Lanes, EveryMemberHasTheScalarKernelsBytesForEveryLawAndInstructionSet) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  for (const char* law : {"dfmrac", "mrac", "none"}) {
    const std::vector<Problem> ps = members(law);
    for (const Problem& p : ps) ASSERT_FALSE(detail::lane_structure(p).empty()) << law;
    for (LaneIsa isa : wide_isas()) {
      const std::vector<SimulationResult> rs = detail::run_lanes(pointers(ps), 0, isa);
      ASSERT_EQ(rs.size(), ps.size());
      for (std::size_t i = 0; i < ps.size(); ++i)
        expect_identical(scalar(ps[i]), rs[i],
                         std::string(law) + " member " + std::to_string(i) + " on " + detail::lane_isa_name(isa));
    }
  }
}

// W(t) of every kind, with parameters of each lane's own: the kinds the lanes evaluate themselves
// (constant, step, square, doublet) and those they take from the scalar code's tables.
TEST(Lanes, EverySignalKindGivesTheScalarBytes) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  const std::vector<std::string> kinds = {"kind=\"constant\", amplitude=%A",
                                          "kind=\"step\", amplitude=%A, time_s=%T",
                                          "kind=\"square\", amplitude=%A, period_s=%P",
                                          "kind=\"doublet\", amplitude=%A, time_s=%T, width_s=%P",
                                          "kind=\"sine\", amplitude=%A, freq_rad_s=%P",
                                          "kind=\"noise\", amplitude=%A, hold_s=0.05, seed=%S",
                                          "kind=\"piecewise\", amplitude=%A, hold_s=1.0, values=[1.0, -0.5, %T]"};
  for (const std::string& kind : kinds) {
    std::vector<Problem> ps;
    for (int i = 0; i < 6; ++i) {
      std::string sig = kind;
      auto put = [&](const std::string& key, const std::string& v) {
        for (std::size_t at; (at = sig.find(key)) != std::string::npos;) sig.replace(at, key.size(), v);
      };
      put("%A", std::to_string(0.5 + 0.3 * i));
      put("%T", std::to_string(0.7 + 1.1 * i));
      put("%P", std::to_string(0.9 + 0.65 * i));
      put("%S", std::to_string(3 + i));
      ps.push_back(test::load("vi_a_square.toml", {"uncertainty.signal={" + sig + "}", "run.duration_s=8",
                                                   "reference.signals.period_s=" + std::to_string(3 + i)}));
    }
    for (LaneIsa isa : wide_isas()) {
      const std::vector<SimulationResult> rs = detail::run_lanes(pointers(ps), 0, isa);
      for (std::size_t i = 0; i < ps.size(); ++i)
        expect_identical(scalar(ps[i]), rs[i], kind + " member " + std::to_string(i));
    }
  }
}

TEST(Lanes, EveryGridPointRecordedAndTheStepFiguresAreTheScalarOnes) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  std::vector<Problem> ps;  // a step command: the step-response figures are defined
  for (const char* g : {"200", "60", "1500"})
    ps.push_back(test::load("vi_a_chirp.toml", {"law.dfmrac.gamma2=" + std::string(g),
                                                "reference.signals={kind=\"step\", "
                                                "amplitude=1.0, time_s=1.0}",
                                                "run.duration_s=6"}));
  ASSERT_TRUE(detail::StepResponse(ps[0], ps[0].run.step_s).applicable());
  for (LaneIsa isa : wide_isas()) {
    const std::vector<SimulationResult> rs = detail::run_lanes(pointers(ps), 1, isa);
    for (std::size_t i = 0; i < ps.size(); ++i) {
      expect_identical(scalar(ps[i], 1), rs[i], "step member " + std::to_string(i));
      EXPECT_EQ(rs[i].metrics.step_overshoot_pct.size(), 1);
    }
  }
}

// A lane that diverges at once, beside others: it ends at its own time with the scalar kernel's
// message, and its neighbours have the bytes they have without it.
TEST(Lanes, ALaneThatDivergesEarlyDoesNotChangeItsNeighbours) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  std::vector<Problem> ps = members("dfmrac");
  ps.resize(3);
  // The same structure; a gain and a delay that drive the loop unstable (it ends at t = 0.222 s).
  const Problem bad = test::load("vi_a_chirp.toml", {"law.dfmrac.gamma2=1e5", "law.dfmrac.tau_s=0.05"});
  const SimulationResult alone = scalar(bad);
  ASSERT_FALSE(alone.completed());
  ASSERT_LT(alone.t_end, 1.0);
  std::vector<Problem> with = {ps[0], bad, ps[1], ps[2]};
  for (LaneIsa isa : wide_isas()) {
    const std::vector<SimulationResult> a = detail::run_lanes(pointers(ps), 0, isa);
    const std::vector<SimulationResult> b = detail::run_lanes(pointers(with), 0, isa);
    expect_identical(alone, b[1], "the diverging lane");
    expect_identical(a[0], b[0], "lane 0 beside it");
    expect_identical(a[1], b[2], "lane 2 beside it");
    expect_identical(a[2], b[3], "lane 3 beside it");
    EXPECT_TRUE(std::isnan(b[1].metrics.max_e_tail) || b[1].t_end < bad.run.tail_start_s);
  }
}

TEST(Lanes, AShorterRunEndsAtItsOwnTime) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  const std::vector<Problem> ps = {test::load("vi_a_chirp.toml", {"run.duration_s=2.5"}),
                                   test::load("vi_a_chirp.toml", {"run.duration_s=9"})};
  for (LaneIsa isa : wide_isas()) {
    const std::vector<SimulationResult> rs = detail::run_lanes(pointers(ps), 0, isa);
    EXPECT_DOUBLE_EQ(rs[0].t_end, 2.5);
    EXPECT_EQ(rs[0].steps, 2500);
    EXPECT_DOUBLE_EQ(rs[1].t_end, 9.0);
    EXPECT_DOUBLE_EQ(rs[0].t.back(), 2.5);
    expect_identical(scalar(ps[0]), rs[0], "the shorter run");
  }
}

// simulate_all over a mix: lane members (two structures), a problem the lanes refuse (VI.B) and a
// member alone in its structure; with step checks, which run in lanes at h / 2 too.
TEST(Lanes, SimulateAllGivesWhatSimulateGives) {
  std::vector<Problem> ps = members("dfmrac");
  ps.resize(5);
  for (Problem& p : ps) p.run.step_check = true;
  ps.push_back(test::load("vi_b.toml"));
  ps.push_back(test::load("vi_a_chirp.toml", {"law.kind=mrac"}));
  ps.push_back(test::load("vi_a_chirp.toml", {"law.kind=mrac", "law.mrac.gamma=20"}));
  ps.push_back(test::load("vi_a_chirp.toml", {"law.kind=none", "run.step_s=0.002"}));
  std::string why;
  EXPECT_TRUE(detail::lane_structure(ps[5], &why).empty());
  EXPECT_NE(why.find("scalar row"), std::string::npos) << why;
  const std::vector<SimulationResult> all = simulate_all(ps);
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const SimulationResult one = simulate(ps[i]);
    expect_identical(one, all[i], "problem " + std::to_string(i));
    ASSERT_EQ(one.step_check.has_value(), all[i].step_check.has_value());
    if (one.step_check) {
      EXPECT_EQ(one.step_check->summary(), all[i].step_check->summary());
      EXPECT_TRUE(same_bits(one.step_check->max_change, all[i].step_check->max_change));
    }
  }
}

TEST(Lanes, TheStepLoopAllocatesNothing) {
  if (wide_isas().empty()) GTEST_SKIP() << "this CPU has no AVX2";
  for (LaneIsa isa : wide_isas()) {
    long news[2] = {0, 0};
    for (int run = 0; run < 2; ++run) {
      const std::vector<Problem> ps = {test::load("vi_a_chirp.toml", {run ? "run.duration_s=20" : "run.duration_s=2"}),
                                       test::load("vi_a_chirp.toml", {"law.dfmrac.tau_s=0.02"})};
      detail::LaneGroupData g;
      std::vector<std::vector<double>> buf(2 * 10);
      g.count = 2;
      g.h = ps[0].run.step_s;
      g.signals = detail::lane_signals;
      g.abort = [] { return false; };
      for (int i = 0; i < 2; ++i) {
        const Problem& p = ps[static_cast<std::size_t>(i)];
        detail::LaneIn& in = g.in[i];
        in.A = -1, in.B = 1, in.Am = -2, in.Bm = 2, in.PB = 0.5, in.K1 = -1, in.K2 = 2, in.W0 = 1, in.omega1 = 0.5;
        in.gamma2 = 200, in.limit = 1e6, in.steps = p.steps(), in.every = p.record_every_steps();
        in.tau = p.tau_steps(), in.tail = 1e9, in.half = 1e9, in.r = &p.r[0], in.w = &p.w_signal;
        const long rows = p.recorded_samples(in.every);
        double** fields[] = {&g.out[i].t,     &g.out[i].r,      &g.out[i].x,  &g.out[i].xm,   &g.out[i].u,
                             &g.out[i].w_hat, &g.out[i].w_true, &g.out[i].tv, &g.out[i].udot2};
        for (int f = 0; f < 9; ++f) {
          buf[static_cast<std::size_t>(i * 10 + f)].assign(static_cast<std::size_t>(rows), 0.0);
          *fields[f] = buf[static_cast<std::size_t>(i * 10 + f)].data();
        }
      }
      g_news = 0;
      g_armed = true;
      if (isa == LaneIsa::kAvx512)
        detail::run_group_avx512(g);
      else
        detail::run_group_avx2(g);
      g_armed = false;
      news[run] = g_news.load();
      EXPECT_FALSE(g.out[0].diverged);
      EXPECT_EQ(g.out[0].steps, ps[0].steps());
    }
    // Two allocations, the delay line's ring and the signal tables, before the first step: the same
    // for 2,000 and 20,000 steps.
    EXPECT_EQ(news[0], 2) << detail::lane_isa_name(isa);
    EXPECT_EQ(news[1], 2) << detail::lane_isa_name(isa);
  }
}

TEST(Lanes, DfmracLanesRefusesWhatItCannotDo) {
  using detail::lane_isa_from;
  EXPECT_EQ(lane_isa_from("scalar", LaneIsa::kAvx512), LaneIsa::kScalar);
  EXPECT_EQ(lane_isa_from("avx2", LaneIsa::kAvx512), LaneIsa::kAvx2);
  EXPECT_EQ(lane_isa_from(nullptr, LaneIsa::kAvx2), LaneIsa::kAvx2);
  EXPECT_EQ(lane_isa_from("", LaneIsa::kAvx2), LaneIsa::kAvx2);
  try {
    lane_isa_from("sse4", LaneIsa::kAvx2);
    ADD_FAILURE() << "an unknown value was taken";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "DFMRAC_LANES = 'sse4' is not one of scalar, avx2, avx512 (or unset: the widest this CPU has, avx2)");
  }
  try {
    lane_isa_from("avx512", LaneIsa::kAvx2);
    ADD_FAILURE() << "a wider instruction set than the CPU's was taken";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "DFMRAC_LANES = 'avx512': this CPU (or this build) has at most avx2");
  }
}

}  // namespace
}  // namespace dfmrac
