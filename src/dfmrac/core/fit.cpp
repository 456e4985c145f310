#include "dfmrac/core/fit.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>

#include "dfmrac/core/require.hpp"
#include "dfmrac/error.hpp"

namespace dfmrac {

namespace {
struct EnvelopeResidual {
  double t, y;
  template <class T>
  bool operator()(const T* const p, T* r) const {  // p = [k, c, e_inf]
    r[0] = p[0] * exp(-p[1] * T(t)) + p[2] - T(y);
    return true;
  }
};
}  // namespace

EnvelopeFit fit_envelope(const std::vector<double>& t, const std::vector<double>& abs_e, double window_s) {
  if (t.size() != abs_e.size() || t.size() < 2)
    throw InputError("envelope fit: need at least two samples of t and |e|");
  detail::require_finite_positive(window_s, "fit.window_s");
  std::vector<double> te, ye;
  double start = t.front(), peak = 0.0, t_peak = t.front();
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] >= start + window_s) {
      te.push_back(t_peak);
      ye.push_back(peak);
      start += window_s * std::floor((t[i] - start) / window_s);
      peak = 0.0;
    }
    if (abs_e[i] >= peak) {
      peak = abs_e[i];
      t_peak = t[i];
    }
  }
  EnvelopeFit fit;
  if (te.size() < 3) return fit;
  // Start: k from the first peak, e_inf from the last, c from where the envelope halves.
  double p[3] = {std::max(ye.front() - ye.back(), 1e-12), 1.0, ye.back()};
  for (std::size_t i = 0; i < te.size(); ++i)
    if (ye[i] - ye.back() < 0.5 * (ye.front() - ye.back())) {
      p[1] = std::log(2.0) / std::max(te[i] - te.front(), window_s);
      break;
    }
  ceres::Problem problem;
  for (std::size_t i = 0; i < te.size(); ++i)
    problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<EnvelopeResidual, 1, 3>(new EnvelopeResidual{te[i], ye[i]}), nullptr, p);
  for (int i = 0; i < 3; ++i) problem.SetParameterLowerBound(p, i, 0.0);
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 200;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  fit.k = p[0];
  fit.rate = p[1];
  fit.e_inf = p[2];
  fit.rms_residual = std::sqrt(2.0 * summary.final_cost / static_cast<double>(te.size()));
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  return fit;
}

}  // namespace dfmrac
