#include "runtime/plant_fault.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace clutchctl::runtime {

using node::FaultValueUnit;
using node::fault_value_unit;
using node::kPlantFaultKinds;
using node::PlantFault;
using node::PlantFaultKind;
using node::to_string;

namespace {
// A finite number filling all of `s` (no trailing garbage).
bool number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size() && std::isfinite(v);
}
}  // namespace

std::string parse_plant_fault(const std::string& spec, PlantFault& out) {
  const std::string what = "--fault '" + spec + "': ";
  const std::size_t at = spec.find('@');
  if (at == std::string::npos) return what + "expected KIND@T[+D][:V]";
  const std::string kind = spec.substr(0, at);
  PlantFault f;
  bool known = false;
  for (int i = 0; i < kPlantFaultKinds; ++i)
    if (kind == to_string(static_cast<PlantFaultKind>(i))) f.kind = static_cast<PlantFaultKind>(i), known = true;
  if (!known) {
    std::string names;
    for (int i = 0; i < kPlantFaultKinds; ++i) names += std::string(i ? ", " : "") + to_string(static_cast<PlantFaultKind>(i));
    return what + "unknown kind '" + kind + "' (one of " + names + ")";
  }
  std::string rest = spec.substr(at + 1), value;
  const std::size_t colon = rest.find(':');
  const bool has_value = colon != std::string::npos;
  if (has_value) value = rest.substr(colon + 1), rest = rest.substr(0, colon);
  const std::size_t plus = rest.find('+');
  if (plus != std::string::npos) {
    if (!number(rest.substr(plus + 1), f.duration) || !(f.duration > 0.0))
      return what + "the duration D must be a positive number of seconds";
    rest = rest.substr(0, plus);
  }
  if (!number(rest, f.start) || f.start < 0.0) return what + "the onset T must be a number of seconds >= 0";
  const FaultValueUnit u = fault_value_unit(f.kind);
  if (has_value) {
    double v = 0.0;
    if (u.unit[0] == '\0') return what + kind + " takes no value";
    if (!number(value, v) || v < u.lo || v > u.hi) {
      char range[96];
      std::snprintf(range, sizeof range, "the value must be a number in [%g, %g] (%s)", u.lo, u.hi, u.unit);
      return what + range;
    }
    f.value = v * u.to_si;
  } else if (u.unit[0] != '\0' && f.kind != PlantFaultKind::SupplyLoss && f.kind != PlantFaultKind::CrcError &&
             f.kind != PlantFaultKind::CounterError) {
    return what + kind + " needs a value (:V in " + u.unit + ")";
  }
  out = f;
  return {};
}

}  // namespace clutchctl::runtime
