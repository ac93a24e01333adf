// IV's valves in air (controller/robust/valve_air.hpp): rates, open times, the air in flight
// after a close command, the quiet time before a rest, the rated-flow correction.
#include <cmath>

#include "check.hpp"
#include "controller/controller.hpp"
#include "controller/robust/valve_air.hpp"

using namespace clutchctl;

namespace {
constexpr double T = 1e-3;
RobustParams iv(int vs) { return valveset_controller(vs, ControllerType::Robust).robust; }
}  // namespace

TEST_CASE("ideal valves: the rated flow as air, none against the supply or below ambient") {
  const ActuatorModel m = valveset_model(1);
  RobustParams rp;  // no valve belief: ideal valves at the paper's Umax, no lags
  const ValveAir air(m, rp, T);
  const double full = m.R * m.T0 * rated_umax(m);
  CHECK(air.rate(0, 2e5) == full && air.rate(1, 2e5) == full);
  CHECK(air.rate(0, m.PS) == 0.0);
  CHECK(air.rate(1, m.P0) == 0.0);
  CHECK(air.open_time(0, 3) == 3 * T);
  CHECK(air.gain(0) == 1.0 && air.gain(1) == 1.0);
}

TEST_CASE("Table II valves: orifice flow and the lags in the open time; without prediction only the dead time") {
  const ActuatorModel m = valveset_model(1);
  const RobustParams rp = iv(1);
  const ValveAir air(m, rp, T);
  const ValveBelief& v = rp.valves;
  CHECK(air.rate(0, 2e5) < m.R * m.T0 * v.umax_supply * 1.0000001);
  CHECK(air.rate(0, 8e5) < air.rate(0, 2e5));  // less flow against a fuller chamber
  CHECK(air.open_time(0, 5) == std::max(0.0, 5 * T + (v.dead_time + v.supply_close_delay) -
                                                  (v.dead_time + v.supply_open_delay)));
  RobustParams off = rp;
  off.predict_delays = false;
  CHECK(ValveAir(m, off, T).open_time(1, 5) == std::max(0.0, 5 * T + v.dead_time - v.dead_time));
  // The planner sees the same valve.
  const PulseValve pv = air.pulse(0, 2e5);
  CHECK(pv.air(5) == air.open_time(0, 5) * air.rate(0, 2e5));
}

TEST_CASE("after the close command the valve still passes its close lag's air; then the pipeline goes quiet") {
  const ActuatorModel m = valveset_model(1);
  const RobustParams rp = iv(1);
  ValveAir air(m, rp, T);
  CHECK(!air.busy());
  CHECK(air.in_flight(0, 2e5) == 0.0);
  for (int k = 0; k < 10; ++k) air.commit(+1);
  CHECK(air.command() == 1 && air.busy());
  const ValveBelief& v = rp.valves;
  const double lag = v.dead_time + v.supply_close_delay;
  // Open now: closing now would still pass the close lag's air.
  CHECK_CLOSE(air.in_flight(0, 2e5), lag * air.rate(0, 2e5), 1e-12, 0.0);
  CHECK(air.in_flight(1, 2e5) == 0.0);
  air.commit(0);  // the close command
  CHECK_CLOSE(air.in_flight(0, 2e5), std::max(0.0, lag - T) * air.rate(0, 2e5), 1e-12, 1e-15);
  // Quiet only after the longest lag and rest_quiet.
  const int quiet = int(std::ceil((v.dead_time + std::max(v.supply_close_delay, v.exhaust_close_delay) +
                                   rp.rest_quiet) / T - 1e-9));
  int busy = 1;  // the close period itself
  while (air.busy() && busy < 1000) {
    air.commit(0);
    ++busy;
  }
  CHECK(busy == quiet);
  CHECK(air.in_flight(0, 2e5) == 0.0);
  CHECK(air.event_within(50));
  air.reset();
  CHECK(!air.busy() && !air.event_within(1000) && air.command() == 0);
}

TEST_CASE("the last valve event is the latest open or close: a long and a short pulse ending together look alike") {
  // Killed a mutation survivor (docs/TESTING.md): the latest event taken as the earlier close
  // of the two valves, so the unused exhaust's "never" made the open count instead.
  const ActuatorModel m = valveset_model(1);
  const RobustParams rp = iv(1);
  for (bool fresh : {true, false}) {
    ValveAir longer(m, rp, T), shorter(m, rp, T);
    if (!fresh) {
      longer.reset();
      shorter.reset();
    }
    for (int k = 0; k < 10; ++k) {
      longer.commit(+1);
      shorter.commit(k == 9 ? +1 : 0);
    }
    longer.commit(0);
    shorter.commit(0);
    int same = 0, n_true = -1;
    for (int wait = 0; wait < 300; ++wait) {
      for (int n = 0; n < 300; n += 7) {
        same += longer.event_within(n) == shorter.event_within(n);
        if (wait == 100 && n_true < 0 && longer.event_within(n)) n_true = n;
      }
      longer.commit(0);
      shorter.commit(0);
    }
    CHECK(same == 300 * 43);
    CHECK(n_true > 0);  // 100 periods after the close, some window still sees it, a short one not
  }
}

TEST_CASE("the rated-flow correction follows the measured air, within its bounds") {
  ValveAir air(valveset_model(1), RobustParams{}, T);
  air.learn_gain(0, 1.2, 0.5, 0.6, 1.5);
  CHECK(air.gain(0) == 1.0 * (1.0 + 0.5 * (1.2 - 1.0)) && air.gain(1) == 1.0);
  for (int k = 0; k < 20; ++k) air.learn_gain(1, 0.51, 0.5, 0.6, 1.5);
  CHECK(air.gain(1) == 0.6);
  const double before = air.rate(1, 3e5);
  air.reset();
  CHECK(air.gain(1) == 1.0 && air.rate(1, 3e5) > before);
}

TEST_MAIN()
