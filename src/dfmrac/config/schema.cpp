#include "dfmrac/config/schema.hpp"

#include <sstream>
#include <stdexcept>

#include "dfmrac/error.hpp"

namespace dfmrac {

namespace {

const std::string kReq = "required";

// The signal kinds (scenario tables `reference.signals`, `uncertainty.signal`, ...).
std::vector<SchemaTable> signal_tables() {
  const SchemaKey kind{"kind", "string", "\"constant\"", "the signal's kind (this table's)"};
  const SchemaKey amp{"amplitude", "number", "1", "the amplitude a"};
  auto t = [&](const std::string& name, const std::string& about, std::vector<SchemaKey> more) {
    std::vector<SchemaKey> keys{kind, amp};
    keys.insert(keys.end(), more.begin(), more.end());
    return SchemaTable{"scenario", "signal: " + name, about, keys};
  };
  return {
      t("constant", "`a`.", {}),
      t("step", "`a` for t >= t0, else 0.", {{"time_s", "number", "0", "the step time t0"}}),
      t("square", "`+a` on [kP, kP + P/2), `-a` on the second half of each period.",
        {{"period_s", "number > 0", "1", "the period P"}}),
      t("sine", "`a sin(w t + phi)`.", {{"freq_rad_s", "number", "1", "w"}, {"phase_rad", "number", "0", "phi"}}),
      t("chirp", "`a sin(w0 t + (w1 - w0) t^2 / (2T))` up to T, then at w1 with a continuous phase.",
        {{"f0_rad_s", "number", "0.5", "w0"},
         {"f1_rad_s", "number", "50", "w1"},
         {"sweep_s", "number > 0", "20", "the sweep time T"}}),
      t("noise",
        "`a (2 u_k - 1)`, u_k uniform on [0, 1) from a counter-based hash (the same on every machine), held "
        "for hold_s.",
        {{"hold_s", "number > 0", "0.05", "the hold time"}, {"seed", "integer >= 0", "1", "the stream"}}),
      t("doublet", "`+a` on [t0, t0 + w), `-a` on [t0 + w, t0 + 2w), else 0.",
        {{"time_s", "number", "0", "t0"}, {"width_s", "number > 0", "1", "the half-width w"}}),
      t("piecewise", "`a v_k` on [k h, (k + 1) h), the last value after.",
        {{"hold_s", "number > 0", "0.05", "the hold time h"}, {"values", "vector", kReq, "v_0, v_1, ..."}}),
      t("bang_bang", "`+a`, changing sign at each switching time.",
        {{"switch_s", "vector of times >= 0, non-decreasing", kReq, "t_1, t_2, ..."}}),
      t("table",
        "`a v(t)`: v linear between the points (t_k, v_k), v_0 before t_0 and the last value after the last "
        "time (a measured or computed signal; Python's simulate(..., r=(t, r)) writes one).",
        {{"times_s", "vector of finite times, increasing", kReq, "t_0, t_1, ..."},
         {"values", "vector, one per time", kReq, "v_0, v_1, ..."}}),
      t("feedback",
        "`+a` or `-a` = `a sgn(f)`, decided from the closed loop's state at a grid point and held; "
        "`uncertainty.signal` only (an adversary for W(t); docs/theory.md section 6).",
        {{"policy", "\"drive_error\", \"oppose_estimate\" or \"lyapunov\" (DF-MRAC)", "\"drive_error\"",
          "f = sigma' W0 Lambda B'P e, -<W0, W_hat>, or the first minus the second over gamma2"},
         {"hold_s", "number >= 0, a whole number of run.step_s", "0", "the decision interval (0: every step)"}}),
  };
}

const std::string kSignalTable = "signal table (below)";  // the type of a key holding a signal

// The scenario file, [meta] and [plant].
std::vector<SchemaTable> scenario_file_tables() {
  return {
      {"scenario",
       "",
       "The tables of a scenario file.",
       {{"meta", "table", "none", "names the run"},
        {"plant", "table", kReq, "the plant and its labels"},
        {"damage", "table", "none", "a model that takes over at a time (Section VII)"},
        {"allocation", "table", "none", "the control allocation G"},
        {"actuators", "table", "none", "servos, rate and position limits, delays"},
        {"uncertainty", "table", "none (no uncertainty)", "the matched and unmatched uncertainty"},
        {"parameters", "table of name = number", "none",
         "named numbers that plant.drift and uncertainty.delta use; --set, studies and tunings vary them as "
         "parameters.<name>"},
        {"reference", "table", kReq, "the reference model and its input r(t)"},
        {"nominal", "table", "matching conditions", "the nominal gains K1, K2"},
        {"law", "table", kReq, "the adaptive law"},
        {"run", "table", "the defaults below", "the run's length, step and windows"}}},
      {"scenario",
       "meta",
       "",
       {{"name", "string", "\"\"", "shown in reports"}, {"description", "string", "\"\"", "free text"}}},
      {"scenario",
       "plant",
       "`xdot = A x + B Lambda (u_act + Delta(t, x)) + Br r + d0 + f_u(t)` (docs/theory.md section 1).",
       {{"A", "n x n matrix", "required unless trim_state", "the state matrix (the design model when drift is given)"},
        {"B", "n x m matrix", kReq, "the input matrix"},
        {"Br", "n x rdim matrix", "zero", "the known reference feed-through (eq. 63)"},
        {"lambda", "m vector, entries > 0", "ones", "the input effectiveness Lambda = diag(lambda) (eq. 55)"},
        {"x0", "n vector", "zero", "the initial state"},
        {"d0", "n vector", "zero", "a constant bias (the trim offsets of a linearised model)"},
        {"keep_states", "1-based state indices, distinct", "all",
         "simulate and design on these states only (rows and columns of A, rows of B and d0, also of [damage])"},
        {"design_states", "1-based state indices after keep_states, distinct", "all",
         "design on these states (and the integrators) only, simulate all: nominal.lqr, the closed-loop reference "
         "model, law.Q and P are the design model's; the other states have x_m = 0 and no weight in P "
         "(docs/theory.md section 7); no theorem covers such a run"},
        {"integrators", "1-based state indices after keep_states, distinct", "none",
         "adds x_int,i' = x_{s_i} - r_i per listed state; needs as many reference signals"},
        {"state_names", "strings, one per state of A, at most 64 characters", "none",
         "labels in summary.json and figures (an integrator of state i is `int <name>`)"},
        {"state_units", "strings, one per state of A (may be empty)", "none", "units beside the names"},
        {"input_names", "strings, one per column of B", "none", "the inputs' names"},
        {"trim_state", "n vector (with drift, without A)", "none",
         "A = the drift's Jacobian d f / d x at this state and t = 0 (central differences): the design model is the "
         "linearisation there"},
        {"drift", "array of n expression strings", "none (A x)",
         "the truth's drift f(x, t), replacing A x in the simulated plant (A stays the design model); the "
         "variables are x1 .. xn, t and the [parameters]; muparser's functions (abs, sign, sqrt, exp, sin, min, "
         "max, ...) and c ? a : b; not with keep_states, integrators or [damage]; no theorem covers such a run "
         "(docs/theory.md section 10)"}}},
  };
}

// Damage, allocation, actuators and the uncertainty.
std::vector<SchemaTable> scenario_model_tables() {
  return {
      {"scenario",
       "damage",
       "From grid time `time_s` on, (A, B, d0) are replaced; every stage of the step that starts at time_s uses "
       "the damaged plant. A damaged run is outside Theorems 1 and 4: no bound is reported.",
       {{"time_s", "number in [0, run.duration_s]", kReq, "the switch time"},
        {"A", "matrix, the size of plant.A", kReq, "the damaged state matrix"},
        {"B", "matrix, the size of plant.B", kReq, "the damaged input matrix"},
        {"d0", "vector, the size of plant.d0", "zero", "the damaged bias"},
        {"severity", "number in [0, 10]", "1",
         "scales the damage increments (A_d - A, B_d - B, d0_d - d0); 0: no damage"}}},
      {"scenario",
       "allocation",
       "",
       {{"G", "m x q matrix", kReq,
         "allocates the q virtual controls to the m actuators (eq. 67): u = G (I - D_hat) u_n - W_hat' sigma"}}},
      {"scenario",
       "actuators",
       "",
       {{"channels", "array of m tables (actuators.channels[i])", kReq, "one per input, in the order of B's columns"}}},
      {"scenario",
       "actuators.channels[]",
       "One actuator channel.",
       {{"name", "string", "\"\"", "a label"},
        {"bandwidth_rad_s", "number >= 0", "0 (no servo)",
         "the first-order servo delta' = sat_rate(bw (u_delayed - delta))"},
        {"rate_limit", "number > 0 (needs a servo)", "inf", "the limit on |delta'|"},
        {"min", "number < max", "-inf",
         "the lower position limit (0 or max = 0: a one-sided surface, whose rest at 0 is not time on a limit)"},
        {"max", "number > min", "inf", "the upper position limit"},
        {"delay_s", "number >= 0, whole steps", "0", "a pure delay of the command"}}},
      {"scenario",
       "uncertainty",
       "`Delta(t, x) = W(t)' sigma(x) + b` with `W(t) = W0 w(t)`; unmatched `f_u(t) = d_u g(t)`.",
       {{"basis", "\"linear\", \"bias_linear\", \"sigmoid\", \"rbf\", \"polynomial\" or \"expressions\"", "\"linear\"",
         "the estimator's sigma = x_S, [1; x_S], [1; tanh(x_S / 2)], Gaussians (uncertainty.rbf) or monomials "
         "(uncertainty.polynomial) of x_S, or uncertainty.functions"},
        {"states", "1-based state indices, distinct (not with expressions)", "all", "the states S the basis uses"},
        {"functions", "array of s expression strings", "required with basis = \"expressions\"",
         "sigma_k(x) of x1 .. xn and the [parameters] (no t); s* is not known, so the ALR row is refused"},
        {"delta", "array of m expression strings", "none (W(t)' sigma(x) + b)",
         "the truth's matched uncertainty Delta(x, t), independent of the estimator's basis (as plant.drift); "
         "not with weights, signal or bias; the W~ metrics are then null and no theorem covers the run"},
        {"rbf", "table (uncertainty.rbf)", "none", "the Gaussian basis's centres and width"},
        {"polynomial", "table (uncertainty.polynomial)", "none", "the monomials"},
        {"weights", "s x m matrix", "zero", "W0"},
        {"signal", kSignalTable, "constant 1", "w(t)"},
        {"bias", "m vector", "zero", "b, a matched constant"},
        {"unmatched", "n vector", "zero", "d_u"},
        {"unmatched_signal", kSignalTable, "constant 1", "g(t)"}}},
      {"scenario",
       "uncertainty.rbf",
       "`phi_i = exp(-|x_S - c_i|^2 / (2 w^2))`; centres listed or on a grid (the last state varies fastest); "
       "at most 1024 functions.",
       {{"centres", "k x |S| matrix (a flat array for one state)", "required unless a grid", "one centre per row"},
        {"grid_min", "|S| vector", "required for a grid", "the box's lower corner"},
        {"grid_max", "|S| vector, >= grid_min", "required for a grid", "the box's upper corner"},
        {"grid_points", "|S| whole numbers >= 1", "required for a grid", "centres per state (1: min = max)"},
        {"width", "number > 0", kReq, "w"},
        {"bias", "boolean", "false", "a leading constant 1"},
        {"normalized", "boolean", "false", "phi_i / sum_j phi_j"}}},
      {"scenario",
       "uncertainty.polynomial",
       "`sigma_k = prod_j x_{S_j}^{e_kj}`: every monomial up to a degree, or the listed exponent rows.",
       {{"degree", "whole number 1 .. 16", "required unless exponents", "the highest total degree"},
        {"constant", "boolean", "true", "with degree: the constant monomial 1 first"},
        {"exponents", "rows of |S| whole numbers 0 .. 16, distinct", "required unless degree",
         "one monomial per row (zeros: the constant)"}}},
  };
}

// The reference model, the nominal gains and the laws but DF-MRAC.
std::vector<SchemaTable> scenario_design_tables() {
  return {
      {"scenario",
       "reference",
       "`xm' = Am xm + Bm r`.",
       {{"Am", "n x n Hurwitz matrix", "required unless closed_loop", "the reference model"},
        {"Bm", "n x rdim matrix", "required unless closed_loop", "the reference input matrix"},
        {"signals", "a signal table, or an array of rdim of them", kReq, "r(t)"},
        {"xm0", "n vector", "zero", "the initial reference state"},
        {"closed_loop", "boolean", "false",
         "Am = A + B G K1 and Bm = Br + B G K2 from the nominal gains (give neither Am nor Bm)"}}},
      {"scenario",
       "nominal",
       "`u_n = K1 x + K2 r`. Without this table the gains come from the matching conditions "
       "`Am = A + B G K1`, `Bm = B G K2 + Br` (eqs. 12-13), which must then hold.",
       {{"K1", "q x n matrix (with K2)", "matching", "the state gain"},
        {"K2", "q x rdim matrix (with K1)", "matching", "the reference gain"},
        {"lqr", "table (nominal.lqr)", "none", "K1 from an LQR design instead, K2 = 0"}}},
      {"scenario",
       "nominal.lqr",
       "K1 from the CARE of (A, B G) restricted to `states`.",
       {{"Q", "symmetric positive semidefinite matrix, or its diagonal", kReq, "the state weight"},
        {"R", "symmetric positive definite matrix, or its diagonal", kReq, "the control weight"},
        {"states", "1-based state indices", "all", "the states the design uses"}}},
      {"scenario",
       "law",
       "",
       {{"kind", "\"none\", \"mrac\", \"dfmrac\", \"cl_mrac\" or \"l1\"", kReq,
         "the adaptive law (cl_mrac: concurrent-learning MRAC, docs/theory.md section 11; l1: L1 adaptive "
         "control, section 12)"},
        {"Q", "n x n symmetric positive definite matrix, or its diagonal", "required unless kind = \"none\"",
         "the Lyapunov weight: P solves Am' P + P Am + Q = 0 (eq. 9)"},
        {"mrac", "table (law.mrac)", "none", "MRAC's gains (also concurrent-learning MRAC's)"},
        {"cl", "table (law.cl)", "none", "concurrent-learning MRAC's history stack"},
        {"l1", "table (law.l1)", "none", "L1 adaptive control's gains and projection sets"},
        {"dfmrac", "table (law.dfmrac)", "none", "DF-MRAC's gains"},
        {"input", "table (law.input)", "none", "the input-uncertainty law"}}},
      {"scenario",
       "law.mrac",
       "MRAC, eqs. 7, 10, 11. Checked even when law.kind is another law.",
       {{"gamma", "number or s vector, > 0", kReq, "Gamma = diag(gamma)"},
        {"modification", "\"none\", \"sigma\" or \"e\"", "\"none\"", "the leakage of (10) or (11)"},
        {"kappa", "number >= 0", "0", "sigma_0 of the leakage"},
        {"w_hat0", "s x m matrix", "zero", "the initial weights"}}},
      {"scenario",
       "law.cl",
       "Concurrent-learning MRAC (law.kind = \"cl_mrac\"): MRAC with law.mrac's gains plus the term "
       "Gamma w_c sum_j sigma_j (Delta_j - W_hat' sigma_j)' over recorded points (docs/theory.md section 11). "
       "Checked even when law.kind is another law.",
       {{"points", "integer 1 to 1000", "20", "the history stack's capacity"},
        {"min_spacing", "number >= 0", "0.1",
         "a point is recorded when |sigma - sigma_last|^2 / |sigma| >= min_spacing"},
        {"weight", "number >= 0", "1", "w_c, the weight of the recorded term"}}},
      {"scenario",
       "law.l1",
       "L1 adaptive control (law.kind = \"l1\", docs/theory.md section 12): the state predictor, projection-based "
       "laws for theta, sigma and omega, and u = G K1 x + u_f with u_f' = -k (eta_hat - G K2 r) on the plant's inputs. "
       "Checked even when "
       "law.kind is another law.",
       {{"gamma", "number >= 0", kReq, "the adaptation gain Gamma (0: no adaptation)"},
        {"k", "number or m vector, > 0", kReq, "the filter gain: C(s) = omega k / (s + omega k)"},
        {"theta_max", "number > 0", kReq, "the projection set |theta_j|_2 <= theta_max"},
        {"sigma_max", "number >= 0", "0", "the projection set |sigma_j| <= sigma_max"},
        {"omega", "[omega_min, omega_max], 0 < omega_min <= omega_max", kReq, "the range of the input gain omega_j"},
        {"epsilon", "number > 0", "0.1",
         "the projection's tolerance (the outer set is sqrt(1 + epsilon) times larger)"},
        {"theta0", "s x m matrix", "zero", "the initial theta_hat"},
        {"sigma0", "m vector", "zero", "the initial sigma_hat"},
        {"omega0", "m vector", "1, clamped into omega", "the initial omega_hat"}}},
  };
}

// DF-MRAC, its input law, and [run].
std::vector<SchemaTable> scenario_law_tables() {
  return {
      {"scenario",
       "law.dfmrac",
       "DF-MRAC, eqs. 19-21, Table 1 and eq. 68 (docs/theory.md sections 1 and 5: the rows and their solves).",
       {{"omega1", "number or s x s matrix, ||omega1||_2 < 1 or exactly I", kReq, "Omega1 (I: Theorem 2)"},
        {"gamma2", "number or m vector, > 0", kReq, "the right factor Gamma2 = diag(gamma2)"},
        {"tau_s", "number > 0, whole steps, at most run.duration_s", kReq, "the delay tau"},
        {"modification", "\"none\", \"sigma\", \"e\", \"alr\", \"optimal\", \"q\", \"composite\" or \"k\"", "\"none\"",
         "the Table 1 row"},
        {"kappa", "number >= 0", "0", "kappa_m of the row"},
        {"window_s", "number > 0, whole steps", "required by q and k", "the window t_d"},
        {"filter_rad_s", "number > 0", "required by composite", "lambda_f of the filters lambda_f / (s + lambda_f)"},
        {"projection_radius", "number > 0 or inf", "inf (off)", "Remark 9: W_hat projected onto |W_hat|_F <= radius"},
        {"w_hat_history", "s x m matrix", "zero", "W_hat(theta) for theta in [-tau, 0)"}}},
      {"scenario",
       "law.input",
       "The input-uncertainty law, eqs. 58-59 and 69; needs law.kind = \"dfmrac\".",
       {{"enabled", "boolean", "true", "false: checked but not used"},
        {"phi", "number or q vector, |phi| < 1 or exactly 1", kReq, "phi_d (1: Remark 11)"},
        {"gamma", "number or q vector, > 0", kReq, "gamma_d"},
        {"tau_s", "number > 0, whole steps", kReq, "tau_d"},
        {"kappa", "number >= 0", "0", "the leakage of (69)"}}},
      {"scenario",
       "run",
       "",
       {{"duration_s", "number > 0, whole steps, at most 1e9 steps", "20", "the run's length"},
        {"step_s", "number > 0", "1e-3", "the RK4 step h"},
        {"divergence_limit", "number > 0", "1e6", "the run ends as diverged when ||x||_inf exceeds it"},
        {"record_every_s", "number >= 0, whole steps", "0 (every step)",
         "the trajectory's sampling; metrics use every step whatever it is"},
        {"tail_start_s", "number in [0, duration_s]", "duration_s / 2",
         "the start of the tail window of max_e_tail, max_w_tilde_tail and rms_w_tilde_tail"},
        {"settle_band", "number or n vector, > 0", "off",
         "reports settle_time_s: per state the last time |e_i| > band_i"},
        {"step_band", "number in (0, 1)", "0.02",
         "the settling band of the step-response figures of merit, as a fraction of each state's move "
         "(docs/scenarios.md, step-response figures of merit)"},
        {"step_check", "bool", "false",
         "also run at step_s / 2 and report each metric's relative change; a run that moves by more than "
         "step_tolerance is not converged (docs/scenarios.md, choosing the step)"},
        {"sample_hold", "bool", "false",
         "the law as the sampled controller of docs/embedding.md at the sample time step_s, the plant's input held "
         "over each step (not with step_check or a feedback uncertainty.signal)"},
        {"step_tolerance", "number in (0, 1)", "0.01", "the largest relative change of a converged run"}}},
  };
}

std::vector<SchemaTable> scenario_tables() {
  std::vector<SchemaTable> v;
  for (auto part : {scenario_file_tables, scenario_model_tables, scenario_design_tables, scenario_law_tables})
    for (auto& t : part()) v.push_back(std::move(t));
  for (auto& s : signal_tables()) v.push_back(std::move(s));
  return v;
}

const SchemaKey kSet{"set", "array of \"key=value\" strings", "none", "overrides applied to the scenario, as --set"};

std::vector<SchemaTable> study_tables() {
  std::vector<SchemaTable> v{
      {"study",
       "",
       "A grid study has [[axis]] tables; a sampled study has [sampling] and [[variable]] instead.",
       {{"study", "table", kReq, "what the study evaluates"},
        {"axis", "array of tables", "required without sampling", "the grid's axes (their product)"},
        {"sampling", "table", "none", "a sampling design instead of a grid"},
        {"variable", "array of tables", "required with sampling", "the sampled variables"},
        {"worst_case", "table (simulation studies)", "none", "a worst-case weight search per point"},
        {"fit", "table (simulation studies)", "none", "an envelope fit per point"}}},
      {"study",
       "study",
       "",
       {{"name", "letters, digits, '_' or '-'", "the file's stem", "names the outputs"},
        {"description", "string", "\"\"", "free text"},
        {"kind", "\"bounds\" or \"simulation\"", kReq, "analysis only, or a simulation per point"},
        {"scenario", "path, relative to the study file", kReq, "the base scenario"},
        kSet,
        {"outputs", "array of output names (docs/studies.md)", "all of the kind's",
         "the columns; max_abs_e_<i> and ise_<i> add the error of state i"},
        {"weights", "array of signal tables (simulation)", "none",
         "a family of weight signals; each point reports the worst member"}}},
      {"study",
       "axis[]",
       "One axis: `values`, or `from`, `to`, `count` and `scale`.",
       {{"name", "a scenario key or an analysis parameter (gamma1, gamma2, tau, alpha, alpha_frac, mu)", kReq,
         "what the axis varies"},
        {"values", "vector of finite numbers", "none", "the values, in order"},
        {"from", "finite number (> 0 on a log scale)", "required without values", "the first value"},
        {"to", "finite number (> 0 on a log scale)", "required without values", "the last value"},
        {"count", "integer in [1, 1e8]; the grid at most 1e9 points", "required without values",
         "the number of values"},
        {"scale", "\"linear\" or \"log\"", "\"linear\"", "the spacing"}}},
      {"study",
       "sampling",
       "docs/sampling.md explains the designs and the statistics written beside the rows.",
       {{"method", "\"monte_carlo\", \"latin_hypercube\", \"sobol\", \"saltelli\" or \"morris\"", kReq,
         "the design; saltelli and morris also write OUT.sensitivity.csv (Sobol indices, Morris effects)"},
        {"count", "integer in [1, 1e7]", kReq,
         "the number of samples (saltelli: base points, k + 2 rows each; morris: trajectories, k + 1 rows each)"},
        {"seed", "integer >= 0 (not for sobol or saltelli)", "1", "the random stream"},
        {"at_most", "table of output = number", "none", "pass/fail thresholds whose probabilities are reported"}}},
      {"study",
       "worst_case",
       "Searches for the worst admissible weight (|W(t)| <= w*) at each point: piecewise constant, bang-bang, gradient "
       "ascent.",
       {{"segments", "integer in [0, 200]", "8", "the piecewise search's segments (0: no piecewise search)"},
        {"evaluations", "integer in [10, 1e7]", "200", "the piecewise search's budget"},
        {"switches", "integer in [0, 200]", "0", "the bang-bang search's switching times (0: no bang-bang search)"},
        {"starts", "integer in [1, 1000]", "4", "the bang-bang search's starts"},
        {"switch_evaluations", "integer in [10, 1e7]", "100", "the bang-bang search's budget per start"},
        {"gradient_segments", "integer in [0, 1e6]", "0",
         "the gradient search's pieces (0: no gradient search; the scalar row n = m = s = 1 only)"},
        {"gradient_evaluations", "integer in [10, 1e7]", "100", "the gradient search's budget (runs with gradients)"}}},
      {"study", "fit", "", {{"window_s", "number > 0", "0.1", "the window of the envelope fit"}}},
  };
  const SchemaKey name{"name", "a scenario key or an analysis parameter, as for [[axis]]", kReq, "what is sampled"};
  const SchemaKey dist{"distribution", "string (this table's)", kReq, "the distribution"};
  auto t = [&](const std::string& d, const std::string& about, std::vector<SchemaKey> more) {
    std::vector<SchemaKey> keys{name, dist};
    keys.insert(keys.end(), more.begin(), more.end());
    v.push_back({"study", "variable: " + d, about, keys});
  };
  t("uniform", "low + u (high - low).",
    {{"low", "finite number < high", kReq, "the lower end"}, {"high", "finite number > low", kReq, "the upper end"}});
  t("normal", "mean + sd Phi^-1(u).",
    {{"mean", "finite number", kReq, "the mean"}, {"sd", "number > 0", kReq, "the deviation"}});
  t("lognormal", "exp(log_mean + log_sd Phi^-1(u)).",
    {{"log_mean", "finite number", kReq, "the mean of ln X"}, {"log_sd", "number > 0", kReq, "the deviation of ln X"}});
  t("truncated_normal", "N(mean, sd^2) conditioned on [low, high] (which must hold probability > 1e-12).",
    {{"mean", "finite number", kReq, "the mean before truncation"},
     {"sd", "number > 0", kReq, "the deviation before truncation"},
     {"low", "finite number < high", kReq, "the lower end"},
     {"high", "finite number > low", kReq, "the upper end"}});
  t("discrete", "The first value whose cumulative weight exceeds u times the total.",
    {{"values", "vector of finite numbers", kReq, "the values"},
     {"weights", "vector >= 0 with a positive sum, one per value", "equal", "their weights"}});
  return v;
}

// The tuning file, [tune], its variables and scenarios.
std::vector<SchemaTable> tune_search_tables() {
  return {
      {"tune",
       "",
       "docs/tuning.md explains the cost, the search and the outputs.",
       {{"tune", "table", kReq, "the search"},
        {"variable", "array of tables", kReq, "the tuned keys"},
        {"scenario", "array of tables", kReq, "the scenarios the cost combines"},
        {"cost", "table", "the defaults below", "the cost's weights"},
        {"constraint", "array of tables", "none", "constraints on each scenario's run"},
        {"refine", "table", "none", "a Ceres Levenberg-Marquardt refinement of the best point"}}},
      {"tune",
       "tune",
       "",
       {{"name", "string", "the file's stem", "names the outputs"},
        {"algorithm", "an NLopt algorithm name (LN_, GN_ or ...)", "\"LN_BOBYQA\"", "the search"},
        {"local_algorithm", "an LN_ algorithm", "\"LN_BOBYQA\"",
         "the local search of a global algorithm that takes one"},
        {"evaluations", "integer in [1, 1e7]", "100", "the budget (every start together)"},
        {"time_limit_s", "number > 0", "3600", "the wall-clock limit"},
        {"seed", "integer >= 0", "1", "NLopt's seed and the starts' draw"},
        {"starts", "integer in [1, evaluations]", "1", "independent starts, run in parallel"},
        {"combine", "\"mean\", \"max\" or \"weighted\"", "\"mean\"", "how the scenarios' costs combine"},
        {"plot", "path, relative to the tuning file", "none", "a gnuplot script run on the outputs"}}},
      {"tune",
       "variable[]",
       "",
       {{"key", "a scenario key, e.g. law.dfmrac.gamma2 (each once)", kReq, "what is tuned"},
        {"lower", "finite number < upper (> 0 on a log scale)", kReq, "the lower bound"},
        {"upper", "finite number > lower", kReq, "the upper bound"},
        {"scale", "\"linear\" or \"log\"", "\"linear\"", "the search's coordinate"},
        {"start", "number in [lower, upper]", "the midpoint (geometric on a log scale)", "the first point"},
        {"mode", "\"set\" or \"scale\"", "\"set\"", "set the key, or multiply each scenario's value by it"},
        {"round", "\"none\" or \"steps\" (mode = \"set\")", "\"none\"", "steps: round a time to whole steps"}}},
      {"tune",
       "scenario[]",
       "",
       {{"file", "path, relative to the tuning file", kReq, "a scenario"},
        kSet,
        {"weight", "finite number > 0", "1", "its weight when combine = \"weighted\""}}},
  };
}

// What a tuning minimises, under which constraints, and its refinement.
std::vector<SchemaTable> tune_objective_tables() {
  return {
      {"tune",
       "cost",
       "Per scenario: J = track_weight sum_i int e_i^2 dt + tv_weight TV(u) + udot_weight int |du/dt|^2 dt + "
       "limit_weight (time on a limit). Divergence ranks first: a point where any of the N scenarios diverges has no "
       "cost and the "
       "objective divergence_floor (1 + sum over its diverged scenarios of (2 - t_end / duration_s) / N), so it ranks "
       "below every "
       "completed point; a completed point whose objective reaches divergence_floor stops the run with an error.",
       {{"track_weight", "finite number >= 0", "1", "the tracking term's weight"},
        {"tv_weight", "finite number >= 0", "0", "total variation of u"},
        {"udot_weight", "finite number >= 0", "0", "the integral of |du/dt|^2"},
        {"limit_weight", "finite number >= 0", "0", "the time on an actuator limit"},
        {"divergence_floor", "finite number > 0", "1e6", "the objective a diverged point starts from (above)"},
        {"constraint_penalty", "finite number >= 0", "1000",
         "the penalty per unit of violation (algorithms without constraints)"},
        {"states", "1-based state indices", "all", "the states of the tracking term"}}},
      {"tune",
       "constraint[]",
       "COBYLA and ISRES take constraints natively, the other algorithms through the penalty.",
       {{"kind",
         "\"overshoot\", \"settling_time\", \"rigorous_bound\", \"delay_margin\", \"step_overshoot\", \"rise_time\" or "
         "\"step_settling_time\"",
         kReq,
         "rigorous_bound: the certified bound on limsup |e|, infeasible where no theorem covers the run; "
         "delay_margin: the simulated delay margin of one input channel; step_overshoot (percent), rise_time and "
         "step_settling_time (s): the step-response figures of merit (docs/scenarios.md), infeasible where a listed "
         "state has none"},
        {"states", "1-based state indices (not for rigorous_bound)", "cost.states (delay_margin: all)",
         "the constrained states"},
        {"max", "finite number > 0 (not for delay_margin)", "required", "the largest value allowed"},
        {"band", "number or one per state, > 0 (settling_time only)", "required by settling_time",
         "the band |x_i - x_m,i| <= band"},
        {"channel", "integer in [1, m] (delay_margin only)", "required by delay_margin", "the delayed input channel"},
        {"min_s", "finite number > 0 (delay_margin only)", "required by delay_margin", "the smallest margin allowed"},
        {"tolerance", "finite number > 0 (delay_margin only)", "required by delay_margin",
         "a run is OK when it completes with max_t |e_i| <= tolerance"},
        {"max_delay_s", "number >= min_s, whole steps (delay_margin only)", "2 min_s, rounded up to whole steps",
         "the bisection's upper end"}}},
      {"tune",
       "refine",
       "Needs combine = \"mean\" or \"weighted\" and a continuous variable.",
       {{"iterations", "integer in [1, 1000]", "20", "Levenberg-Marquardt iterations"},
        {"fd_step", "number in (0, 0.1]", "1e-4", "the central-difference step on the unit cube"}}},
  };
}

std::vector<SchemaTable> tune_tables() {
  std::vector<SchemaTable> v = tune_search_tables();
  for (auto& t : tune_objective_tables()) v.push_back(std::move(t));
  return v;
}

SchemaTable run_table(const std::string& file, const std::string& about) {
  return {
      file,
      "run[]",
      about,
      {{"name", file == "batch" ? "letters, digits, '_' or '-' (each once)" : "string", kReq, "names the run's output"},
       {"scenario", "path, relative to this file", kReq, "the scenario"},
       kSet,
       {"caption", "string", "\"\"", "the run's line in the tables"}}};
}

std::vector<SchemaTable> batch_tables() {
  return {
      {"batch",
       "",
       "",
       {{"batch", "table", "none", "the batch's options"}, {"run", "array of tables", kReq, "the runs"}}},
      {"batch",
       "batch",
       "",
       {{"name", "string", "\"\"", "shown in the tables"},
        {"description", "string", "\"\"", "free text"},
        {"plot", "path, relative to the batch file", "none", "a gnuplot script run with dir='OUT'"},
        {"states", "1-based state indices", "none",
         "tabulate max|e_i| of these states in metrics.md, in place of the norms over all states (which would mix "
         "their "
         "units); metrics.csv has both"},
        {"limits", "boolean", "false", "also tabulate the time on an actuator limit, and a per-channel actuator table"},
        {"residual", "boolean", "false",
         "also tabulate max and RMS over the tail of the residual |Delta(x, t) - W_hat' sigma(x)| (what the adaptive "
         "term leaves of the matched uncertainty; defined also when Delta is outside the estimator's basis)"},
        {"step_response", "boolean", "false",
         "also tabulate the step-response figures of merit of the listed states (overshoot %, rise, settling, peak "
         "time; docs/scenarios.md), empty where undefined; needs states"}}},
      run_table("batch", "One run: its own folder OUT/<name>."),
  };
}

std::vector<SchemaTable> margin_tables() {
  return {
      {"margin", "", "", {{"margin", "table", kReq, "the test"}, {"run", "array of tables", kReq, "the runs"}}},
      {"margin",
       "margin",
       "Per run and channel, the largest added delay with max|e_i| <= tolerance, and the stability margin: the "
       "largest with a completed run whose error envelope does not grow (include/dfmrac/margin.hpp; bisection).",
       {{"name", "string", "the file's stem", "names the outputs"},
        {"max_delay_s", "number > 0", "0.5", "the largest delay tried"},
        {"tolerance", "number > 0", kReq, "the largest allowed max|e_i|"},
        {"states", "1-based state indices", "all", "the states whose error is tested"},
        {"channels", "1-based actuator channels", kReq, "the channels delayed, one at a time"}}},
      run_table("margin", "One run."),
  };
}

std::string heading(const SchemaTable& t) {
  if (t.table.empty()) return "Top level";
  if (t.table.rfind("signal: ", 0) == 0) return "Signal `kind = \"" + t.table.substr(8) + "\"`";
  if (t.table.rfind("variable: ", 0) == 0) return "[[variable]] `distribution = \"" + t.table.substr(10) + "\"`";
  if (t.table.size() > 2 && t.table.compare(t.table.size() - 2, 2, "[]") == 0) {
    const std::string name = t.table.substr(0, t.table.size() - 2);
    return name.find('.') == std::string::npos ? "[[" + name + "]]" : "`" + name + "[i]`";
  }
  return "[" + t.table + "]";
}

// Markdown cells: a '|' would end the cell.
std::string cell(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

const std::vector<std::string>& schema_files() {
  static const std::vector<std::string> files{"scenario", "study", "tune", "batch", "margin"};
  return files;
}

const std::vector<SchemaTable>& schema() {
  static const std::vector<SchemaTable> all = [] {
    std::vector<SchemaTable> v;
    for (auto* part : {&scenario_tables, &study_tables, &tune_tables, &batch_tables, &margin_tables})
      for (auto& t : (*part)()) v.push_back(std::move(t));
    return v;
  }();
  return all;
}

std::vector<std::string> schema_keys(const std::string& file, const std::string& table) {
  for (const SchemaTable& t : schema())
    if (t.file == file && t.table == table) {
      std::vector<std::string> keys;
      for (const SchemaKey& k : t.keys) keys.push_back(k.key);
      return keys;
    }
  throw std::logic_error("schema: no table '" + table + "' in the " + file + " schema");
}

std::string schema_markdown(const std::string& kind) {
  const std::string file = kind == "tuning" ? "tune" : kind;  // the docs call it a tuning file
  const auto& files = schema_files();
  bool known = file.empty();
  for (const auto& f : files) known = known || f == file;
  if (!known)
    throw InputError("schema: unknown file kind '" + file +
                     "' (allowed: scenario, study, tune or tuning, batch, margin)");
  std::ostringstream out;
  if (file.empty())
    out << "# Input files: every key\n\n"
           "Generated by `dfmrac schema` from the tables the readers take their keys from "
           "(`src/dfmrac/config/schema.cpp`); a test fails when this file and the program differ. A key not listed "
           "is refused; every message names the key, the value and what is allowed. `--set key=value` "
           "changes any scenario key. Matrices, vectors, CSV matrices and indices follow the conventions of "
           "docs/scenarios.md; a list of indices given as `[]` is the key left out (`--set plant.integrators=[]` "
           "unsets it). Every index is 1-based, in the files, in `--set` paths and in messages alike: "
           "`--set 'actuators.channels[3].delay_s=0.01'` delays the third channel, `--set "
           "'uncertainty.weights[2][1]=1.5'` sets row 2, column 1 of a matrix, and `[[variable]]` tables are "
           "`variable[1]`, `variable[2]`, ... in order.\n";
  for (const auto& f : files) {
    if (!file.empty() && f != file) continue;
    out << "\n" << (file.empty() ? "## " : "# ") << f << " files\n";
    for (const SchemaTable& t : schema()) {
      if (t.file != f) continue;
      out << "\n" << (file.empty() ? "### " : "## ") << heading(t) << "\n\n";
      if (!t.about.empty()) out << t.about << "\n\n";
      out << "| key | type and allowed values | default | meaning |\n|---|---|---|---|\n";
      for (const SchemaKey& k : t.keys)
        out << "| `" << k.key << "` | " << cell(k.type) << " | " << cell(k.default_value) << " | " << cell(k.meaning)
            << " |\n";
    }
  }
  return out.str();
}

}  // namespace dfmrac
