#include "sim/open_loop.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace clutchctl {

void run_open_loop(const PlantParams& params, const std::uint8_t* cmd, std::size_t n,
                   const OpenLoopSegment* segments, std::size_t n_segments, double* x1_out, double* p_out) {
  for (std::size_t i = 0; i < n_segments; ++i) {
    const OpenLoopSegment& s = segments[i];
    if (!(s.begin < s.end && s.end <= n))
      throw std::invalid_argument("segment " + std::to_string(i) + " is not inside the record");
    if (!(std::isfinite(s.x1) && std::isfinite(s.p) && s.p > 0.0))
      throw std::invalid_argument("segment " + std::to_string(i) + " starts at a non-finite state");
  }
  PlantParams pp = params;
  // The true state is compared with the record; no measurement is drawn.
  pp.x1_noise = pp.p_noise = pp.x1_quant = pp.p_quant = 0.0;
  Plant plant(pp);
  const ActuatorModel& m = pp.model;
  for (std::size_t i = 0; i < n_segments; ++i) {
    const OpenLoopSegment& s = segments[i];
    const double x1 = std::fmin(std::fmax(s.x1, 0.0), m.x1_max);
    plant.set_state(State(x1, 0.0, s.p * m.V(x1)));
    for (std::size_t k = s.begin;; ++k) {
      x1_out[k] = plant.state()(0);
      p_out[k] = plant.pressure();
      if (k + 1 == s.end) break;
      plant.step(ValveCommand{(cmd[k] & 1u) != 0, (cmd[k] & 2u) != 0});
    }
  }
}

}  // namespace clutchctl
