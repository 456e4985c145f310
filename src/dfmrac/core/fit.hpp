#pragma once
// Exponential envelope fit for the convergence-rate check of Corollary 2:
//   |e(t)| ~ k e^{-c t} + e_inf,
// least squares on the peaks of |e| over consecutive windows, solved with Ceres
// (Levenberg-Marquardt, automatic derivatives, k, c, e_inf >= 0).
#include <vector>

namespace dfmrac {

struct EnvelopeFit {
  double k = 0.0, rate = 0.0, e_inf = 0.0;
  double rms_residual = 0.0;
  bool converged = false;
};

/// Peaks of |e| over windows of `window_s` (the envelope), then the fit. t and abs_e are the
/// samples of one run (same length, t increasing).
EnvelopeFit fit_envelope(const std::vector<double>& t, const std::vector<double>& abs_e, double window_s);

}  // namespace dfmrac
