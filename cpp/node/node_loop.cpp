#include "node/node_loop.hpp"

#include <algorithm>

#include "can/frames.hpp"

namespace clutchctl::node {

NodeLoopResult run_node_loop(const ControllerNodeConfig& controller, const PlantNodeConfig& plant,
                             const ChangeSchedule& changes, const double* ref, std::size_t n) {
  NodeLoopResult r;
  r.trip_log.reserve(NodeLoopResult::kMaxTripLog);
  ControllerNode ctrl(controller);
  PlantNode twin(plant);
  twin.set_changes(changes);
  constexpr std::int64_t kMs = 1000000;
  std::uint8_t counter = 0;
  std::uint64_t trips_before = 0, tracking_before = 0, drift_before = 0;
  std::int64_t ack_until = -1;  // the TCU sends enable = 0 up to this tick (a latched trip's acknowledgement)
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::int64_t>(i);
    const std::int64_t now = k * kMs;
    const TxFrame s = twin.tick(now, k == 0 ? 0 : 1);
    if (twin.sensor_sent()) ctrl.on_frame(s.id, s.data, s.dlc, now);
    if (k % 10 == 0) {
      TxFrame f;
      f.id = can::kReferenceId;
      can::encode(can::ReferenceFrame{ref[i], !(k < ack_until), can::TypeCode::Unspecified, counter}, f.data);
      counter = can::next_counter(counter);
      ctrl.on_frame(f.id, f.data, f.dlc, now);
    }
    const ControllerTick t = ctrl.tick(now);
    twin.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
    const ControllerNodeStats& st = ctrl.stats();
    if (st.trips != trips_before) {
      trips_before = st.trips;
      NodeLoopTrip trip;
      trip.tick = k;
      trip.faults = t.active;
      trip.tracking = st.tracking_trips != tracking_before;
      trip.drift = st.drift_trips != drift_before;
      if (trip.tracking) {
        const TrackingMonitor::Rule rule = ctrl.tracking().last_rule();
        trip.tracking_rule = rule == TrackingMonitor::Rule::Force   ? "force"
                             : rule == TrackingMonitor::Rule::Creep ? "creep"
                                                                    : "stroke";
      }
      trip.x1 = twin.plant().state()(0);
      trip.x1_ref = ref[i];
      if (r.trip_log.size() < NodeLoopResult::kMaxTripLog) r.trip_log.push_back(trip);
      // A latched fault waits for the TCU's enable = 0: it sends it from its next reference on.
      if (t.active & kRationalityFaults) ack_until = (k / 10 + 1) * 10 + 20;
    }
    tracking_before = st.tracking_trips;
    drift_before = st.drift_trips;
  }
  const ControllerNodeStats& st = ctrl.stats();
  r.ticks = static_cast<std::int64_t>(n);
  r.trips = st.trips;
  r.tracking_trips = st.tracking_trips;
  r.drift_trips = st.drift_trips;
  r.faults_ever = st.faults_ever;
  r.max_tracking_ratio = ctrl.tracking().max_ratio();
  r.max_creep_ratio = ctrl.tracking().max_creep_ratio();
  r.max_force_ratio = ctrl.tracking().max_force_ratio();
  r.max_drift_ratio = ctrl.drift().max_ratio();
  return r;
}

}  // namespace clutchctl::node
