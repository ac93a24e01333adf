// The measurement stream a controller sees on the 9 s benchmark: one closed-loop run (the same
// run_closed_loop that Python calls) on the realistic plant with sensor noise, recorded once and
// replayed to time Controller::step alone.
#pragma once

#include <cstdlib>

#include <cstddef>
#include <vector>

#include "benchmark_sequence.hpp"  // tests/cpp: the Fig. 2 reconstruction
#include "sim/closed_loop.hpp"

namespace bench {

struct Stream {
  std::vector<double> x1, p, ref;  // measured position [m], measured pressure [Pa], reference [m]
  std::size_t size() const { return ref.size(); }
};

// Realistic plant (Table II/IV delays, orifice flow, 16 l/s exhaust) and noisy sensors, so that
// the filter and every branch of the tick see what they would see on the bench.
inline clutchctl::PlantParams stream_plant(int valveset) {
  clutchctl::PlantParams pp = clutchctl::valveset_plant(valveset, /*realistic=*/true);
  pp.x1_noise = 5e-6;  // [m]
  pp.p_noise = 200.0;  // [Pa]
  return pp;
}

inline Stream record_stream(const clutchctl::ControllerParams& cp, int valveset) {
  const std::vector<double> ref = reference(2);
  const clutchctl::RunLog L =
      clutchctl::run_closed_loop(cp, stream_plant(valveset), ref.data(), ref.size());
  return Stream{L.x1_meas, L.p_meas, L.ref};
}

// Controller 1..4 (I..IV) by the one table of names (controller/controller.hpp).
inline clutchctl::ControllerType type_of(int roman) { return clutchctl::kControllerTypeNames[roman - 1].type; }
inline const char* roman(int i) { return clutchctl::kControllerTypeNames[i - 1].paper; }

// Sample k of the stream as the tick's input.
inline clutchctl::ControllerInput input_at(const Stream& s, std::size_t k) {
  clutchctl::ControllerInput in;
  in.x1 = s.x1[k];
  in.p = s.p[k];
  in.x1_ref = s.ref[k];
  return in;
}

// CLUTCHCTL_BENCH_REST_STACK=n: IV with RobustParams::rest_stack = n (concurrent learning,
// eq (IV.10)) instead of its default, to time that estimator on the same kind of stream.
inline void bench_env(clutchctl::ControllerParams& cp) {
  const char* s = std::getenv("CLUTCHCTL_BENCH_REST_STACK");
  if (s && cp.type == clutchctl::ControllerType::Robust) cp.robust.rest_stack = std::atoi(s);
}

// What the loops add up so that the compiler keeps every tick.
inline double sink_of(const clutchctl::ControllerOutput& o) { return o.cmd.w() + o.V1; }

}  // namespace bench
