#include "dfmrac/basis.hpp"

#include "dfmrac/error.hpp"

namespace dfmrac {

Basis::Kind Basis::kind_from_string(const std::string& name, const std::string& key) {
  if (name == "linear") return Kind::kLinear;
  if (name == "bias_linear") return Kind::kBiasLinear;
  if (name == "sigmoid") return Kind::kSigmoid;
  throw InputError(key + " = \"" + name + "\": unknown basis (allowed: linear, bias_linear, sigmoid)");
}

const char* Basis::kind_name(Kind k) {
  switch (k) {
    case Kind::kLinear: return "linear";
    case Kind::kBiasLinear: return "bias_linear";
    case Kind::kSigmoid: return "sigmoid";
  }
  return "?";
}

}  // namespace dfmrac
