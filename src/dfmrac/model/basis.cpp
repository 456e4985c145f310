#include "dfmrac/basis.hpp"

#include "dfmrac/error.hpp"

namespace dfmrac {

Basis::Kind Basis::kind_from_string(const std::string& name, const std::string& key) {
  if (name == "linear") return Kind::kLinear;
  if (name == "bias_linear") return Kind::kBiasLinear;
  if (name == "sigmoid") return Kind::kSigmoid;
  if (name == "rbf") return Kind::kRbf;
  if (name == "polynomial") return Kind::kPolynomial;
  if (name == "expressions") return Kind::kExpressions;
  throw InputError(key + " = \"" + name +
                   "\": unknown basis (allowed: linear, bias_linear, sigmoid, rbf, polynomial, expressions)");
}

const char* Basis::kind_name(Kind k) {
  switch (k) {
    case Kind::kLinear:
      return "linear";
    case Kind::kBiasLinear:
      return "bias_linear";
    case Kind::kSigmoid:
      return "sigmoid";
    case Kind::kRbf:
      return "rbf";
    case Kind::kPolynomial:
      return "polynomial";
    case Kind::kExpressions:
      return "expressions";
  }
  return "?";
}

}  // namespace dfmrac
