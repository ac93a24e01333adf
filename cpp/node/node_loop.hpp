// The deploy node logic in closed loop without a bus: a TCU (a reference frame every 10 ms) ->
// ControllerNode (clutchd's logic, its Supervisor with every monitor) -> PlantNode (the bench
// twin, clutch-plant's logic) -> ControllerNode, one period per tick, frames encoded and decoded
// as on the bus. For the false-alarm runs over the evaluation matrix (docs/SAFETY.md, "False
// alarms over the evaluation matrix", benchmarks/false_alarms.py): it counts every trip, which
// monitor set it and how far the real piston was from its target then. A latched trip is
// acknowledged as a TCU would (enable = 0 for 20 ms at its next reference, then 1), so one trip
// does not blind the rest of the run. Allocates once (the trip log, bounded).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "node/controller_node.hpp"
#include "node/plant_node.hpp"
#include "plant/change_schedule.hpp"

namespace clutchctl::node {

struct NodeLoopTrip {
  std::int64_t tick = 0;       // the first safe tick of the trip
  std::uint16_t faults = 0;    // fault:: bits active then
  bool tracking = false;       // the tracking monitor set ModelInconsistent
  bool drift = false;          // the slow-drift monitor did
  // The tracking monitor's rule: "stroke", "creep" or "force" (static strings; "" otherwise).
  const char* tracking_rule = "";
  double x1 = 0.0, x1_ref = 0.0;  // [m] the real piston and the genuine target then
};

struct NodeLoopResult {
  std::int64_t ticks = 0;
  std::uint64_t trips = 0, tracking_trips = 0, drift_trips = 0;
  std::uint16_t faults_ever = 0;
  double max_tracking_ratio = 0.0;  // the tracking monitor's longest episode, of its limit
  double max_creep_ratio = 0.0;     // its largest creep, of the creep threshold
  double max_force_ratio = 0.0;     // its largest force creep, of its threshold
  double max_drift_ratio = 0.0;     // the drift CUSUM's largest value, of its threshold
  std::vector<NodeLoopTrip> trip_log;  // the first kMaxTripLog trips
  static constexpr std::size_t kMaxTripLog = 64;
};

// ref: the genuine target per tick [m] (n ticks). changes: the plant's schedule (empty: none),
// applied by the twin's plant as in `simulate`.
NodeLoopResult run_node_loop(const ControllerNodeConfig& controller, const PlantNodeConfig& plant,
                             const ChangeSchedule& changes, const double* ref, std::size_t n);

}  // namespace clutchctl::node
