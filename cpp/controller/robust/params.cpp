#include "controller/robust/params.hpp"

namespace clutchctl {

const char* to_string(RobustMode m) noexcept {
  switch (m) {
    case RobustMode::Settle: return "settle";
    case RobustMode::Move: return "move";
    case RobustMode::Pulse: return "pulse";
    case RobustMode::Hold: return "hold";
    case RobustMode::Release: return "release";
  }
  return "unknown";
}

std::string RobustParams::validate() const {
  const std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  if (!(fine_max >= fine_min)) return must_be("fine_max", "at least fine_min, at most 0.1 m", fine_max);
  // An aim longer than the shortest move that uses it would end that move before it starts.
  if (!(land_max <= land_min)) return must_be("land_max", "at most land_min", land_max);
  if (rest_stack != 0 && rest_stack < 4) return must_be("rest_stack", "0 or at least 4 (one rest per parameter)", rest_stack);
  return {};
}

}  // namespace clutchctl
