// Shared helpers of the node and runtime tests: frames as a sender would build them, and a lockstep
// bench (plant node -> controller node -> plant node) with no OS in between.
#pragma once

#include <cstdint>
#include <vector>

#include "can/frames.hpp"
#include "node/controller_node.hpp"
#include "node/plant_node.hpp"

namespace helpers {

using namespace clutchctl;
using namespace clutchctl::node;

constexpr std::int64_t kMs = 1000000;  // [ns]

struct Sender {  // a TCU or sensor that numbers its frames correctly
  std::uint8_t counter = 0;
  TxFrame sensor(double x1, double p) {
    TxFrame f;
    f.id = can::kSensorId;
    can::encode(can::SensorFrame{x1, p, counter}, f.data);
    counter = can::next_counter(counter);
    return f;
  }
  TxFrame reference(double x1_ref, bool enable = true, can::TypeCode t = can::TypeCode::Unspecified) {
    TxFrame f;
    f.id = can::kReferenceId;
    can::encode(can::ReferenceFrame{x1_ref, enable, t, counter}, f.data);
    counter = can::next_counter(counter);
    return f;
  }
};

inline RxResult feed(ControllerNode& n, const TxFrame& f, std::int64_t now) {
  return n.on_frame(f.id, f.data, f.dlc, now);
}

inline can::ValveCmdFrame valves_of(const TxFrame& f) {
  can::ValveCmdFrame v;
  can::decode(f.data, f.dlc, v);
  return v;
}

inline can::StatusFrame status_of(const TxFrame& f) {
  can::StatusFrame s;
  can::decode(f.data, f.dlc, s);
  return s;
}

inline ControllerNodeConfig default_config(int valveset = 1) {
  ControllerNodeConfig c;
  c.controller = valveset_controller(valveset);
  return c;
}

// For tests that feed a fixed sensor reading with no plant behind it: the rationality monitors
// (on by default) rightly refuse a position that never moves while the valves move air, so the
// tests of the frame checks, timeouts, time arithmetic and the loop run with them off;
// test_rationality and test_fault_matrix test them against the plant.
inline ControllerNodeConfig without_rationality(ControllerNodeConfig c) {
  c.rationality.enabled = false;
  return c;
}
inline ControllerNodeConfig fixed_sensor_config(int valveset = 1) { return without_rationality(default_config(valveset)); }

// The closed loop through the two nodes, one period per step, the plant's sample reaching the
// controller in the same period (delay 0) or in the next one (delay 1).
struct Bench {
  ControllerNode ctrl;
  PlantNode plant;
  Sender tcu;
  std::int64_t now = 0;
  int delay = 0;
  bool plant_alive = true;   // false: the plant node stops (its process died): no step, no frame
  bool sensor_link = true;   // false: the plant runs on, its frames do not arrive (a sensor outage)
  TxFrame pending_sensor{};
  bool have_pending = false;
  std::vector<ControllerTick> ticks;
  bool record = true;

  Bench(const ControllerNodeConfig& c, const PlantNodeConfig& p) : ctrl(c), plant(p) {}

  ControllerTick step(double ref, bool enable = true) {
    if (plant_alive) {
      const TxFrame s = plant.tick(now, now == 0 ? 0 : 1);
      if (sensor_link && delay == 0) feed(ctrl, s, now);
      else if (sensor_link) {
        if (have_pending) feed(ctrl, pending_sensor, now);
        pending_sensor = s;
        have_pending = true;
      }
    }
    if ((now / kMs) % 10 == 0) feed(ctrl, tcu.reference(ref, enable), now);
    const ControllerTick t = ctrl.tick(now);
    plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
    if (record) ticks.push_back(t);
    now += kMs;
    return t;
  }
};

inline PlantNodeConfig plant_config(int valveset = 1, bool realistic = false) {
  PlantNodeConfig p;
  p.plant = valveset_plant(valveset, realistic);
  return p;
}

}  // namespace helpers
