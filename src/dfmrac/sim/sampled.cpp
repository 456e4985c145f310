// The sample-and-hold mode (run.sample_hold): the scenario's law as the sampled controller of
// controller.hpp, at the sample time run.step_s, closing the loop around the scenario's plant, whose
// input is held over each step. It is what a loop of one's own around dfmrac::Controller computes
// (tests/unit/test_controller.cpp checks it to 1e-12 against such a loop), and it converges to the
// continuous run at first order in the step (docs/embedding.md).
#include <cmath>

#include "dfmrac/controller.hpp"
#include "dfmrac/sim/recorder.hpp"
#include "dfmrac/simulator.hpp"

namespace dfmrac::detail {

namespace {
using K = Kernel<Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic, Eigen::Dynamic>;

// The plant side: the scenario without its law (the controller is outside), validated as such.
Problem plant_of(const Problem& p) {
  Problem q = p;
  q.law = LawOptions{};
  q.law.Q = p.law.Q;
  q.run.sample_hold = false;
  q.run.step_check = false;
  q.P.resize(0, 0);
  q.validate();
  return q;
}

// r(t) as the scenario gives it, into a preallocated vector.
void reference_at(const Problem& p, double t, Eigen::VectorXd& r) {
  for (int i = 0; i < p.rdim(); ++i) r(i) = p.r[static_cast<std::size_t>(i)](t);
}
}  // namespace

SimulationResult record_sampled(const Problem& p, long every) {
  const Problem plant = plant_of(p);
  K::Model md(plant);
  md.external_u = true;
  K::State st(md, plant);
  st.w_hold = md.w_signal.amplitude;
  Controller law(p);
  law.reset();
  Eigen::VectorXd r(p.rdim());
  Eigen::MatrixXd what(p.s(), p.m());
  Eigen::VectorXd dhat(p.q());
  // The controller's output at grid point k (x_k measured, r(t_k)), held by the plant from there.
  auto sample = [&](double t) {
    reference_at(p, t, r);
    const Eigen::VectorXd& u = law.step(t, st.z.x, r);
    what = law.weights();
    dhat = law.input_estimate();
    K::hold_input(md, st, u, what, dhat);
  };
  // Grid point k + 1: the plant's step with the held input, then the controller's next sample.
  auto step = [&](double t1) {
    if (!K::advance_held(md, st)) return false;
    try {
      sample(t1);
    } catch (const InputError&) {
      throw;
    } catch (const std::runtime_error&) {  // the controller's u or W_hat became non-finite
      return false;
    }
    return true;
  };
  return record_steps<K>(
      p, md, st, every, [&] { sample(0.0); }, step);
}

}  // namespace dfmrac::detail
