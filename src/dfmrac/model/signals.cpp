#include "dfmrac/signals.hpp"

#include <cmath>
#include <sstream>

#include "dfmrac/error.hpp"

namespace dfmrac {

double hash_uniform(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ULL + index + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

double Signal::bound() const {
  if (kind != Kind::kPiecewise && kind != Kind::kTable) return std::fabs(amplitude);  // linear: its largest point
  double m = 0.0;
  for (double v : values) m = std::max(m, std::fabs(v));
  return std::fabs(amplitude) * m;
}

namespace {
void need_positive(double v, const std::string& key, const char* field) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    std::ostringstream os;
    os << key << '.' << field << " = " << v << ": need a finite value > 0";
    throw InputError(os.str());
  }
}
void need_finite(double v, const std::string& key, const char* field) {
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << key << '.' << field << " = " << v << ": need a finite number";
    throw InputError(os.str());
  }
}
}  // namespace

// table: as many finite values as times, the times finite and strictly increasing.
void Signal::validate_table(const std::string& key) const {
  if (times_s.empty()) throw InputError(key + ".times_s: need at least one time");
  if (values.size() != times_s.size())
    throw InputError(key + ".values has " + std::to_string(values.size()) + " entries: need one per time (" +
                     std::to_string(times_s.size()) + " in times_s)");
  for (std::size_t i = 0; i < times_s.size(); ++i) {
    std::ostringstream os;
    if (!std::isfinite(times_s[i]) || (i > 0 && !(times_s[i] > times_s[i - 1])))
      os << element_key(key + ".times_s", i) << " = " << times_s[i] << ": need finite times, each > the one before";
    else if (!std::isfinite(values[i]))
      os << element_key(key + ".values", i) << " = " << values[i] << ": need a finite number";
    if (!os.str().empty()) throw InputError(os.str());
  }
}

void Signal::validate(const std::string& key) const {
  need_finite(amplitude, key, "amplitude");
  need_finite(time_s, key, "time_s");
  need_finite(phase_rad, key, "phase_rad");
  switch (kind) {
    case Kind::kSquare:
      need_positive(period_s, key, "period_s");
      break;
    case Kind::kSine:
      need_finite(freq_rad_s, key, "freq_rad_s");
      break;
    case Kind::kChirp:
      need_finite(f0_rad_s, key, "f0_rad_s");
      need_finite(f1_rad_s, key, "f1_rad_s");
      need_positive(sweep_s, key, "sweep_s");
      break;
    case Kind::kNoise:
      need_positive(hold_s, key, "hold_s");
      break;
    case Kind::kDoublet:
      need_positive(width_s, key, "width_s");
      break;
    case Kind::kPiecewise:
      need_positive(hold_s, key, "hold_s");
      if (values.empty()) throw InputError(key + ".values: need at least one value");
      for (std::size_t i = 0; i < values.size(); ++i)
        if (!std::isfinite(values[i])) {
          std::ostringstream os;
          os << element_key(key + ".values", i) << " = " << values[i] << ": need a finite number";
          throw InputError(os.str());
        }
      break;
    case Kind::kBangBang:
      if (switch_s.empty()) throw InputError(key + ".switch_s: need at least one switching time");
      for (std::size_t i = 0; i < switch_s.size(); ++i)
        if (!std::isfinite(switch_s[i]) || switch_s[i] < 0.0 || (i > 0 && switch_s[i] < switch_s[i - 1])) {
          std::ostringstream os;
          os << element_key(key + ".switch_s", i) << " = " << switch_s[i]
             << ": need finite times >= 0, each >= the one before";
          throw InputError(os.str());
        }
      break;
    case Kind::kTable:
      validate_table(key);
      break;
    case Kind::kFeedback:
      if (!(hold_s >= 0.0) || !std::isfinite(hold_s)) {
        std::ostringstream os;
        os << key << ".hold_s = " << hold_s << ": need a finite value >= 0 (0: decide at every step)";
        throw InputError(os.str());
      }
      break;
    default:
      break;
  }
}

Signal::Kind Signal::kind_from_string(const std::string& name, const std::string& key) {
  if (name == "constant") return Kind::kConstant;
  if (name == "step") return Kind::kStep;
  if (name == "square") return Kind::kSquare;
  if (name == "sine") return Kind::kSine;
  if (name == "chirp") return Kind::kChirp;
  if (name == "noise") return Kind::kNoise;
  if (name == "doublet") return Kind::kDoublet;
  if (name == "piecewise") return Kind::kPiecewise;
  if (name == "bang_bang") return Kind::kBangBang;
  if (name == "feedback") return Kind::kFeedback;
  if (name == "table") return Kind::kTable;
  throw InputError(key + ".kind = \"" + name +
                   "\": unknown signal (allowed: constant, step, square, sine, chirp, noise, doublet, piecewise, "
                   "bang_bang, feedback, table)");
}

const char* Signal::kind_name(Kind k) {
  switch (k) {
    case Kind::kConstant:
      return "constant";
    case Kind::kStep:
      return "step";
    case Kind::kSquare:
      return "square";
    case Kind::kSine:
      return "sine";
    case Kind::kChirp:
      return "chirp";
    case Kind::kNoise:
      return "noise";
    case Kind::kDoublet:
      return "doublet";
    case Kind::kPiecewise:
      return "piecewise";
    case Kind::kBangBang:
      return "bang_bang";
    case Kind::kFeedback:
      return "feedback";
    case Kind::kTable:
      return "table";
  }
  return "?";
}

Signal::Policy Signal::policy_from_string(const std::string& name, const std::string& key) {
  if (name == "drive_error") return Policy::kDriveError;
  if (name == "oppose_estimate") return Policy::kOpposeEstimate;
  if (name == "lyapunov") return Policy::kLyapunov;
  throw InputError(key + ".policy = \"" + name +
                   "\": unknown policy (allowed: drive_error, oppose_estimate, lyapunov)");
}

}  // namespace dfmrac
