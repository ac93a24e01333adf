// The deploy controller node: fail-safe, recovery, valve limits on the frames it sends.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "check.hpp"
#include "node/node_loop.hpp"
#include "node_helpers.hpp"
#include "plant/truck.hpp"

using namespace helpers;
namespace fault = can::fault;

namespace {

constexpr double kP = 1.5e5;  // a plausible chamber pressure [Pa]

// A node that has seen good inputs long enough to leave the startup safe state.
struct Warm {
  ControllerNode n;
  Sender sns, tcu;
  std::int64_t now = 0;
  double p = kP;  // the pressure the sensor reports
  // A fixed reading: node_helpers.hpp, without_rationality.
  explicit Warm(const ControllerNodeConfig& c = default_config()) : n(without_rationality(c)) {}
  ControllerTick tick(double x1 = 5e-3, double ref = 10e-3, bool sensor = true, bool enable = true) {
    if (sensor) feed(n, sns.sensor(x1, p), now);
    if ((now / kMs) % 10 == 0) feed(n, tcu.reference(ref, enable), now);
    const ControllerTick t = n.tick(now);
    now += kMs;
    return t;
  }
  void warm_up() {
    for (int i = 0; i < 30; ++i) tick();
  }
};

bool closed(const ControllerTick& t) {
  const can::ValveCmdFrame v = valves_of(t.valve);
  return !v.supply && !v.exhaust && !t.cmd.supply && !t.cmd.exhaust;
}

// Status frames among the ticks, decoded.
std::uint16_t faults_until_status(Warm& w, int max_ticks = 10) {
  for (int i = 0; i < max_ticks; ++i) {
    const ControllerTick t = w.tick();
    if (t.has_status) return status_of(t.status).faults;
  }
  return 0xFFFF;
}

}  // namespace

TEST_CASE("startup: safe until sensors and a reference are trusted, then it acts") {
  Warm w;
  const ControllerTick first = w.n.tick(0);
  CHECK(first.safe);
  CHECK(first.active & fault::kSensorTimeout);
  CHECK(first.active & fault::kReferenceTimeout);
  CHECK(closed(first));
  w.now = kMs;
  int k_recovered = -1;
  for (int k = 1; k < 40; ++k) {
    const ControllerTick t = w.tick(5e-3, 10e-3);
    if (!t.safe && k_recovered < 0) k_recovered = k;
  }
  // 10 good sensor frames in a row and a reference newer than the last faulty tick.
  CHECK(k_recovered == 10);
  CHECK(w.n.stats().recoveries == 1);
  // Far below the target: the controller supplies air.
  CHECK(w.tick(5e-3, 10e-3).cmd.supply);
}

TEST_CASE("sensor timeout: both closed one period after the timeout, fault in the status") {
  Warm w;
  w.warm_up();
  CHECK(!w.tick().safe);
  const std::int64_t last_sensor = w.now - kMs;
  int first_safe_ms = -1;
  std::uint16_t status_faults = 0;
  for (int i = 0; i < 20; ++i) {
    const ControllerTick t = w.tick(5e-3, 10e-3, /*sensor=*/false);
    if (t.safe && first_safe_ms < 0) {
      first_safe_ms = int((w.now - kMs - last_sensor) / kMs);
      CHECK(closed(t));
    }
    if (t.has_status && first_safe_ms >= 0) status_faults |= status_of(t.status).faults;
  }
  CHECK(first_safe_ms == 6);  // 5 ms timeout: the tick 6 ms after the last frame is safe
  CHECK(status_faults & fault::kSensorTimeout);
  CHECK(w.n.stats().trips == 1);
  // The largest sample age seen at a tick: 20 ms of silence after the last frame.
  CHECK(w.n.stats().max_sensor_age_ns == 20 * kMs);
}

TEST_CASE("max sensor age: one period on a steady stream, the longest silence otherwise") {
  Warm w;
  w.warm_up();
  // The frame is fed at the tick's own time: age 0 on a steady stream.
  CHECK(w.n.stats().max_sensor_age_ns == 0);
  w.tick(5e-3, 10e-3, false);
  w.tick(5e-3, 10e-3, false);
  w.tick(5e-3, 10e-3, false);
  w.tick();
  CHECK(w.n.stats().max_sensor_age_ns == 3 * kMs);
  CHECK(w.n.stats().trips == 0);
}

TEST_CASE("bad CRC: one frame is reported, two in a row trip; recovery after 10 good frames") {
  Warm w;
  w.warm_up();
  TxFrame bad = w.sns.sensor(5e-3, kP);
  bad.data[3] ^= 0x10;
  CHECK(feed(w.n, bad, w.now) == RxResult::BadCrc);
  ControllerTick t = w.n.tick(w.now);
  w.now += kMs;
  CHECK(!t.safe);  // one rejected frame: the last command is held for that tick
  std::uint16_t f = faults_until_status(w);
  CHECK(f & fault::kSensorE2E);
  CHECK(!(f & fault::kSensorTimeout));
  // Two in a row.
  for (int i = 0; i < 2; ++i) {
    TxFrame b = w.sns.sensor(5e-3, kP);
    b.data[0] ^= 0xFF;
    CHECK(feed(w.n, b, w.now) == RxResult::BadCrc);
    t = w.n.tick(w.now);
    w.now += kMs;
  }
  CHECK(t.safe);
  CHECK(t.active & fault::kSensorE2E);
  CHECK(closed(t));
  int back = -1;
  for (int i = 1; i <= 30 && back < 0; ++i)
    if (!w.tick().safe) back = i;
  CHECK(back >= 10);
  CHECK(back <= 20);  // 10 good frames and the next 10 ms reference
}

namespace {
// The consecutive-error rule alone: the E2E windows tolerate any number of errors (they would
// otherwise trip at the 3rd error in 20 frames, or at the 2nd while a stream is still in Init
// as the 10 ms reference is for 150 ms, and hide the rule; node/e2e.hpp).
ControllerNodeConfig error_limit_only(int limit) {
  ControllerNodeConfig c = fixed_sensor_config();
  c.e2e_error_limit = limit;
  for (E2EWindowParams* w : {&c.e2e.sensor, &c.e2e.reference}) {
    w->max_error_init = w->max_error_valid = w->window_size;
    w->min_ok_init = w->min_ok_valid = 1;
  }
  return c;
}

// One tick with an intact sensor frame, or a corrupted one (bad CRC) when `in` is the sensor
// and `bad`; with `in` the reference, an intact or corrupted reference frame too. A corrupted
// frame does not use up its sender's counter: the receiver never accepted it.
ControllerTick frame_tick(Warm& w, Input in, bool bad) {
  auto send = [&](Sender& s, bool sensor, bool corrupt) {
    const std::uint8_t counter = s.counter;
    TxFrame f = sensor ? s.sensor(5e-3, kP) : s.reference(10e-3);
    if (corrupt) {
      f.data[0] ^= 0xFF;
      s.counter = counter;
    }
    CHECK((feed(w.n, f, w.now) == RxResult::Accepted) == !corrupt);
  };
  send(w.sns, true, bad && in == Input::Sensor);
  if (in == Input::Reference) send(w.tcu, false, bad);
  const ControllerTick t = w.n.tick(w.now);
  w.now += kMs;
  return t;
}
}  // namespace

TEST_CASE("consecutive rejected frames trip at exactly the e2e_error_limit-th in a row; recovery counted exactly") {
  constexpr std::uint16_t kTimeouts = fault::kSensorTimeout | fault::kReferenceTimeout;
  for (int limit : {1, 2, 3, 4})
    for (Input in : {Input::Sensor, Input::Reference}) {
      const std::uint16_t bit = in == Input::Sensor ? fault::kSensorE2E : fault::kReferenceE2E;
      Warm w(error_limit_only(limit));
      w.warm_up();
      CHECK(!w.tick().safe);
      // limit - 1 rejected frames in a row are not a fault; an accepted one starts the count again.
      for (int i = 0; i < limit - 1; ++i) CHECK(!frame_tick(w, in, true).safe);
      CHECK(!frame_tick(w, in, false).safe);
      int tripped_at = -1;
      for (int i = 1; i <= limit + 3 && tripped_at < 0; ++i) {
        const ControllerTick t = frame_tick(w, in, true);
        if (!t.safe) continue;
        tripped_at = i;
        CHECK(t.active & bit);
        CHECK(!(t.active & kTimeouts));  // the rule, not a timeout (sensor: 5 ms > 4 ticks)
        CHECK(closed(t));
      }
      CHECK(tripped_at == limit);
      CHECK(w.n.stats().trips == 1);
      // The way back (Recovery::Auto): recovery_frames (10) good sensor frames in a row and a
      // reference accepted after the last faulty tick. A sensor fault restarts the run of good
      // frames: back at the 10th intact tick. A reference fault does not: the sensor's run
      // stands, so the first intact reference recovers.
      int back = -1;
      for (int i = 1; i <= 15 && back < 0; ++i)
        if (!frame_tick(w, Input::Reference, false).safe) back = i;
      CHECK(back == (in == Input::Sensor ? ControllerNodeConfig{}.recovery_frames : 1));
      CHECK(w.n.stats().recoveries == 2);  // the start-up one and this one
    }
  // With the defaults (limit 2 and the E2E window, which alone trips at the 3rd error: its
  // MaxErrorStateValid is 2), a stream of bad CRCs trips at its 2nd frame.
  Warm w;
  w.warm_up();
  CHECK(!frame_tick(w, Input::Sensor, true).safe);
  const ControllerTick t = frame_tick(w, Input::Sensor, true);
  CHECK(t.safe && (t.active & fault::kSensorE2E));
}

TEST_CASE("counter: a repeated frame is rejected, a frozen sender trips") {
  Warm w;
  w.warm_up();
  const TxFrame f = w.sns.sensor(5e-3, kP);
  CHECK(feed(w.n, f, w.now) == RxResult::Accepted);
  CHECK(feed(w.n, f, w.now) == RxResult::BadCounter);
  w.n.tick(w.now);
  w.now += kMs;
  // A sender that repeats its last frame forever.
  ControllerTick t;
  for (int i = 0; i < 3; ++i) {
    feed(w.n, f, w.now);
    t = w.n.tick(w.now);
    w.now += kMs;
  }
  CHECK(t.safe);
  CHECK(t.active & fault::kSensorE2E);
  // A jump of more than max_delta (3) is rejected once, then the stream resynchronises.
  Warm v;
  v.warm_up();
  v.sns.counter = can::next_counter(can::next_counter(can::next_counter(can::next_counter(v.sns.counter))));
  CHECK(feed(v.n, v.sns.sensor(5e-3, kP), v.now) == RxResult::BadCounter);
  CHECK(feed(v.n, v.sns.sensor(5e-3, kP), v.now) == RxResult::Accepted);
  // Two lost frames (delta 3) are accepted.
  v.sns.counter = can::next_counter(can::next_counter(v.sns.counter));
  CHECK(feed(v.n, v.sns.sensor(5e-3, kP), v.now) == RxResult::Accepted);
}

TEST_CASE("implausible or non-finite measurements trip: position, pressure") {
  struct Case { double x1, p; std::uint16_t bit; };
  const Case cases[] = {{28e-3, kP, fault::kBadPosition}, {NAN, kP, fault::kBadPosition},
                        {-1.5e-3, kP, fault::kBadPosition}, {5e-3, NAN, fault::kBadPressure},
                        {5e-3, 0.1e5, fault::kBadPressure}, {5e-3, 16e5, fault::kBadPressure}};
  for (const Case& c : cases) {
    Warm w;
    w.warm_up();
    w.p = c.p;
    const ControllerTick t = w.tick(c.x1, 10e-3);
    w.p = kP;
    CHECK(t.safe);
    CHECK(t.active & c.bit);
    CHECK(closed(t));
    // A good sample again: recovery after 10 frames and a fresh reference.
    int back = -1;
    for (int i = 1; i <= 30 && back < 0; ++i)
      if (!w.tick().safe) back = i;
    CHECK(back >= 10);
  }
}

TEST_CASE("reference: out of range trips, timeout trips, enable = 0 closes without a fault") {
  {
    Warm w;
    w.warm_up();
    while (((w.now / kMs) % 10) != 0) w.tick();
    const ControllerTick t = w.tick(5e-3, 27e-3);
    CHECK(t.safe);
    CHECK(t.active & fault::kBadReference);
    CHECK(closed(t));
  }
  {
    Warm w;
    w.warm_up();
    const std::int64_t last_ref = (w.now - kMs) / (10 * kMs) * (10 * kMs);
    ControllerTick t;
    int safe_at = -1;
    for (int i = 0; i < 80 && safe_at < 0; ++i) {
      feed(w.n, w.sns.sensor(5e-3, kP), w.now);  // sensors only
      t = w.n.tick(w.now);
      if (t.safe) safe_at = int((w.now - last_ref) / kMs);
      w.now += kMs;
    }
    CHECK(safe_at == 51);
    CHECK(t.active & fault::kReferenceTimeout);
  }
  {
    Warm w;
    w.warm_up();
    ControllerTick t;
    for (int i = 0; i < 12; ++i) t = w.tick(5e-3, 10e-3, true, /*enable=*/false);
    CHECK(!t.safe);
    CHECK(!t.enabled);
    CHECK(closed(t));
    CHECK(t.active == 0);
    bool saw_status = false;
    for (int i = 0; i < 10; ++i) {
      const ControllerTick s = w.tick(5e-3, 10e-3, true, false);
      if (s.has_status) {
        saw_status = true;
        const can::StatusFrame st = status_of(s.status);
        CHECK(!st.enabled);
        CHECK(st.faults == 0);
        CHECK(st.off_reason == can::OffReasonCode::None);
      }
    }
    CHECK(saw_status);
    // Enable again: it acts at once (no fault, no recovery wait).
    while (((w.now / kMs) % 10) != 0) w.tick(5e-3, 10e-3, true, false);
    CHECK(w.tick(5e-3, 10e-3, true, true).cmd.supply);
  }
}

TEST_CASE("bus events: bus-off and failed sends trip until cleared; error passive is reported") {
  Warm w;
  w.warm_up();
  w.n.on_bus_event(BusEvent::ErrorPassive);
  CHECK(!w.tick().safe);
  w.n.on_bus_event(BusEvent::BusOff);
  ControllerTick t = w.tick();
  CHECK(t.safe);
  CHECK(t.active & fault::kCanBusOff);
  CHECK(w.tick().safe);
  w.n.on_bus_event(BusEvent::Restarted);
  int back = -1;
  for (int i = 1; i <= 30 && back < 0; ++i)
    if (!w.tick().safe) back = i;
  CHECK(back > 0);
  w.n.on_bus_event(BusEvent::TxFailed);
  t = w.tick();
  CHECK(t.safe);
  CHECK(t.active & fault::kTxFailed);
  w.n.on_bus_event(BusEvent::TxOk);
  for (int i = 0; i < 25; ++i) t = w.tick();
  CHECK(!t.safe);
  CHECK(w.n.stats().faults_ever & fault::kCanErrorPassive);
}

TEST_CASE("status: every 10 ticks, with overruns, lateness and receive errors") {
  Warm w;
  w.warm_up();
  int statuses = 0;
  w.n.on_timing(123000, 2);
  TxFrame bad = w.sns.sensor(5e-3, kP);
  bad.data[5] ^= 1;
  feed(w.n, bad, w.now);
  can::StatusFrame s{};
  for (int i = 0; i < 10; ++i) {
    const ControllerTick t = w.tick();
    if (t.has_status) {
      ++statuses;
      s = status_of(t.status);
    }
  }
  CHECK(statuses == 1);
  CHECK(s.overruns == 2);
  CHECK(s.faults & fault::kOverrun);
  CHECK(s.faults & fault::kSensorE2E);
  CHECK(s.sensor_rx_errors == 1);
  CHECK_CLOSE(s.max_lateness_s, 125e-6, 0, 1e-9);  // 5 us steps
  CHECK(s.enabled);
  CHECK(s.controller_type == can::TypeCode::Combined);
  // The next one starts afresh.
  for (int i = 0; i < 10; ++i) {
    const ControllerTick t = w.tick();
    if (t.has_status) s = status_of(t.status);
  }
  CHECK(s.faults == 0);
  CHECK(s.sensor_rx_errors == 0);
  CHECK(s.overruns == 2);  // since start
}

TEST_CASE("type request: the TCU switches the law") {
  Warm w;
  w.warm_up();
  while (((w.now / kMs) % 10) != 0) w.tick();
  feed(w.n, w.tcu.reference(10e-3, true, can::TypeCode::Local), w.now);
  w.n.tick(w.now);
  w.now += kMs;
  CHECK(w.n.active_type() == can::TypeCode::Local);
}

TEST_CASE("exhaust safe state: supply closed at once, exhaust opened, never both") {
  ControllerNodeConfig c = default_config();
  c.safe_state = SafeState::Exhaust;
  c.controller.timing.changeover = 3e-3;
  c.controller.timing.min_on = 10e-3;  // a fault does not wait for it
  Warm w(c);
  w.warm_up();
  CHECK(w.tick(5e-3, 10e-3).cmd.supply);  // below target: supplying
  std::vector<ControllerTick> t;
  // The sensor reports an impossible position: the fault trips in this very tick.
  for (int i = 0; i < 12; ++i) t.push_back(w.tick(NAN, 10e-3));
  int closed_at = -1, exhaust_at = -1;
  for (int i = 0; i < 12; ++i) {
    CHECK(!(t[std::size_t(i)].cmd.supply && t[std::size_t(i)].cmd.exhaust));
    if (t[std::size_t(i)].safe && closed_at < 0) {
      closed_at = i;
      CHECK(!t[std::size_t(i)].cmd.supply);
    }
    if (t[std::size_t(i)].cmd.exhaust && exhaust_at < 0) exhaust_at = i;
  }
  CHECK(closed_at == 0);
  CHECK(exhaust_at == closed_at + 3);  // after the 3 ms changeover
}

TEST_CASE("exhaust safe state after a sensor timeout: the stale close came first") {
  ControllerNodeConfig c = default_config();
  c.safe_state = SafeState::Exhaust;
  c.controller.timing.changeover = 3e-3;
  Warm w(c);
  w.warm_up();
  CHECK(w.tick(5e-3, 10e-3).cmd.supply);
  std::vector<ControllerTick> t;
  for (int i = 0; i < 12; ++i) t.push_back(w.tick(5e-3, 10e-3, false));
  // Stale tick 1 holds the supply, tick 2 closes it (not yet a fault), the timeout trips at
  // +6 ms and the exhaust opens then: the changeover has long passed.
  CHECK(t[0].cmd.supply && !t[0].safe);
  CHECK(!t[1].cmd.supply && !t[1].cmd.exhaust && !t[1].safe);
  CHECK(!t[4].safe && !t[4].cmd.exhaust);
  CHECK(t[5].safe && t[5].cmd.exhaust);
  for (const ControllerTick& k : t) CHECK(!(k.cmd.supply && k.cmd.exhaust));
}

TEST_CASE("enable_toggle recovery: latched until the TCU disables and enables again") {
  ControllerNodeConfig c = default_config();
  c.recovery = Recovery::EnableToggle;
  Warm w(c);
  for (int i = 0; i < 40; ++i) w.tick();
  CHECK(w.tick().safe);  // even the startup fault is latched
  for (int i = 0; i < 20; ++i) w.tick(5e-3, 10e-3, true, false);
  ControllerTick t;
  for (int i = 0; i < 25; ++i) t = w.tick(5e-3, 10e-3, true, true);
  CHECK(!t.safe);
  // A sensor fault latches again.
  for (int i = 0; i < 8; ++i) w.tick(5e-3, 10e-3, false);
  for (int i = 0; i < 40; ++i) t = w.tick();
  CHECK(t.safe);
}

TEST_CASE("shutdown frame: both closed, next counter") {
  Warm w;
  w.warm_up();
  const ControllerTick t = w.tick(5e-3, 10e-3);
  CHECK(t.cmd.supply);
  const TxFrame f = w.n.shutdown_frame();
  const can::ValveCmdFrame v = valves_of(f);
  CHECK(f.id == can::kValveCmdId);
  CHECK(!v.supply && !v.exhaust);
  CHECK(v.counter == can::next_counter(valves_of(t.valve).counter));
}

namespace {
// Independent check of the frames sent: never both open; openings of a valve at least
// `interval` ticks apart; a valve stays open `on` ticks and closed `off` ticks, except where the
// node forced it closed (safe state or disabled); `change` ticks with both closed between one
// valve and the other.
struct LimitCheck {
  int interval, on, off, change;
  int violations = 0, openings = 0;
  void run(const std::vector<ControllerTick>& ticks) {
    int last_open[2] = {-100000, -100000}, last_change[2] = {-100000, -100000};
    bool prev[2] = {false, false};
    int last_close[2] = {-100000, -100000};
    for (int k = 0; k < int(ticks.size()); ++k) {
      const can::ValveCmdFrame f = valves_of(ticks[std::size_t(k)].valve);
      const bool raw_both = (ticks[std::size_t(k)].valve.data[1] & 0x30) == 0x30;
      if (raw_both) ++violations;
      const bool v[2] = {f.supply, f.exhaust};
      const bool forced = ticks[std::size_t(k)].safe || !ticks[std::size_t(k)].enabled;
      for (int i = 0; i < 2; ++i) {
        if (v[i] && !prev[i]) {
          ++openings;
          if (k - last_open[i] < interval) ++violations;
          if (k - last_change[i] < off) ++violations;
          if (k - last_close[1 - i] < change) ++violations;
          last_open[i] = k;
          last_change[i] = k;
        } else if (!v[i] && prev[i]) {
          if (k - last_change[i] < on && !forced) ++violations;
          last_change[i] = k;
          last_close[i] = k;
        }
      }
      prev[0] = v[0];
      prev[1] = v[1];
    }
  }
};

double benchmark_ref(int k) {
  const double t = k * 1e-3;
  const double steps[][2] = {{0.5, 0}, {1.5, 16e-3}, {2.0, 10e-3}, {2.5, 7e-3}, {3.5, 5e-3}, {4.0, 4e-3}, {4.5, 0}};
  for (const auto& s : steps)
    if (t < s[0]) return s[1];
  return 0.0;
}
}  // namespace

TEST_CASE("valve limits hold on the sent frames, with faults injected (valveset 2: 20 ms)") {
  for (const bool with_limits : {false, true}) {
    ControllerNodeConfig c = default_config(2);
    if (with_limits) {
      c.controller.timing.min_on = 3e-3;
      c.controller.timing.min_off = 4e-3;
      c.controller.timing.changeover = 2e-3;
    }
    Bench b(c, plant_config(2));
    std::srand(7);
    for (int k = 0; k < 4500; ++k) {
      // Faults: sensor dropouts and corrupted frames now and then.
      b.plant_alive = !(k % 700 > 690);
      if (k % 333 == 0) b.ctrl.on_bus_event(BusEvent::TxFailed);
      if (k % 333 == 2) b.ctrl.on_bus_event(BusEvent::TxOk);
      b.step(benchmark_ref(k));
    }
    LimitCheck lc{20, with_limits ? 3 : 0, with_limits ? 4 : 0, with_limits ? 2 : 0};
    lc.run(b.ticks);
    CHECK(lc.violations == 0);
    CHECK(lc.openings >= 10);  // it did act
    CHECK(b.ctrl.stats().trips > 5);
  }
}

TEST_CASE("lockstep over frames tracks the benchmark like the simulation") {
  for (int delay : {0, 1}) {
    Bench b(default_config(1), plant_config(1));
    b.delay = delay;
    double worst_end_err = 0, worst_5mm_err = 0;
    for (int k = 0; k < 4500; ++k) {
      b.step(benchmark_ref(k));
      // End of each dwell after the first step. The paper asks for a steady-state error below
      // 0.2 mm in the engage/disengage area around 5 mm, relaxed elsewhere: checked on the
      // 5 mm dwell (measured 0.12 mm for both delays); every other dwell ends inside the
      // 0.4 mm dead band (measured up to 0.30 mm; where the piston stops in it is not
      // controlled).
      if ((k + 1) % 500 == 0 && k > 600) {
        const double e = std::fabs(b.plant.plant().state()(0) - benchmark_ref(k));
        double& worst = benchmark_ref(k) == 5e-3 ? worst_5mm_err : worst_end_err;
        if (e > worst) worst = e;
      }
    }
    CHECK(worst_5mm_err > 0);  // the 5 mm dwell was checked
    CHECK(worst_5mm_err < 0.2e-3);
    CHECK(worst_end_err < 0.4e-3);
    CHECK(b.ctrl.stats().trips == 0);  // startup only: the node started safe, never tripped
    CHECK(b.ctrl.stats().recoveries == 1);
  }
}

// ---- Stale samples, loop gaps, bus-off by traffic, configuration checks --------------------

namespace {
// The position the node decodes from a sensor frame carrying x1 (0.5 um steps).
double decoded_x1(double x1) {
  TxFrame f;
  can::encode(can::SensorFrame{x1, kP, 0}, f.data);
  can::SensorFrame d;
  can::decode(f.data, f.dlc, d);
  return d.x1_m;
}
bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }
}  // namespace

TEST_CASE("stale sample: the last command is held one tick, then both close before the timeout") {
  Warm w;
  w.warm_up();
  const ControllerTick before = w.tick(5e-3, 10e-3);
  CHECK(before.cmd.supply);  // far below the target: supplying
  std::vector<ControllerTick> t;
  for (int i = 0; i < 6; ++i) t.push_back(w.tick(5e-3, 10e-3, /*sensor=*/false));
  // Tick 1: held, and the controller did not run (its output is the previous tick's).
  CHECK(t[0].cmd.supply && !t[0].safe && t[0].active == 0);
  CHECK(valves_of(t[0].valve).supply);
  CHECK(same(t[0].ctrl.x2_hat, before.ctrl.x2_hat) && same(t[0].ctrl.V1, before.ctrl.V1));
  // Ticks 2..5: closed, no fault yet (the 5 ms timeout has not passed).
  for (int i = 1; i < 5; ++i) {
    CHECK(closed(t[std::size_t(i)]));
    CHECK(!t[std::size_t(i)].safe);
    CHECK(t[std::size_t(i)].active == 0);
    CHECK(t[std::size_t(i)].ctrl.reason == OffReason::None);  // no sample: withheld, not "bad"
  }
  // Tick 6: the timeout trips.
  CHECK(t[5].safe && (t[5].active & fault::kSensorTimeout));
  CHECK(w.n.stats().stale_held == 1);
  CHECK(w.n.stats().stale_closed == 4);
  CHECK(w.n.stats().trips == 1);
}

TEST_CASE("stale sample: one late frame keeps the loop acting; stale_hold_ticks = 0 closes at once") {
  {
    Warm w;
    w.warm_up();
    CHECK(w.tick().cmd.supply);
    CHECK(w.tick(5e-3, 10e-3, false).cmd.supply);  // late frame: held
    // Two frames in the next period (the late one and the current one): acting again.
    feed(w.n, w.sns.sensor(5e-3, kP), w.now);
    const ControllerTick t = w.tick();
    CHECK(t.cmd.supply && !t.safe);
    CHECK(w.n.stats().stale_closed == 0);
  }
  {
    ControllerNodeConfig c = default_config();
    c.stale_hold_ticks = 0;
    Warm w(c);
    w.warm_up();
    CHECK(w.tick().cmd.supply);
    const ControllerTick t = w.tick(5e-3, 10e-3, false);
    CHECK(closed(t) && !t.safe);
    CHECK(w.n.stats().stale_held == 0 && w.n.stats().stale_closed == 1);
  }
}

TEST_CASE("stale sample: closing goes through the valve limits (minimum on time)") {
  ControllerNodeConfig c = default_config();
  c.controller.timing.min_on = 4e-3;
  Warm w(c);
  w.warm_up();
  // Let the supply close (at the target), then open it again and lose the sensor at once.
  for (int i = 0; i < 20; ++i) w.tick(10e-3, 10e-3);
  CHECK(!w.tick(10e-3, 10e-3).cmd.supply);
  while (((w.now / kMs) % 10) != 0) w.tick(10e-3, 10e-3);
  const ControllerTick opened = w.tick(5e-3, 10e-3);  // new reference 10 mm, position 5 mm
  CHECK(opened.cmd.supply);
  bool open[4];
  for (int i = 0; i < 4; ++i) open[i] = w.tick(5e-3, 10e-3, false).cmd.supply;
  // Open at tick 0; min_on 4 ms keeps it open through tick 3 although the close starts at tick 2
  // (stale tick 2); closed at tick 4.
  CHECK(open[0] && open[1] && open[2]);
  CHECK(!open[3]);
}

TEST_CASE("stale sample: the velocity filter never sees a repeated position") {
  // A piston moving at 20 mm/s; the sensor misses g periods. The node's x2_hat must be what the
  // filter gives on the samples that arrived, not what it gives on a repeated sample: the hold
  // tick does not run the controller, the closed ticks run it on "no sample", which it bridges
  // up to two times and restarts its filter at rest after more (the Controller's own rule).
  for (const int g : {1, 2, 4}) {
    Warm w;
    auto x_at = [](int k) { return 3e-3 + 20e-6 * k; };
    int k = 0, recovered = -1;
    ControllerTick t;
    while (recovered < 0 && k < 40) {
      t = w.tick(x_at(k), 10e-3);
      if (!t.safe) recovered = k;
      ++k;
    }
    CHECK(recovered > 0);
    // Every sample since the first went through the filter (no sensor fault at start-up here:
    // the first frame came with the first tick), in the safe ticks too.
    VelocityFilter mine(w.n.config().controller.filter_pole, 1e-3), repeated = mine;
    for (int j = 0; j < k; ++j) {
      mine.update(decoded_x1(x_at(j)));
      repeated.update(decoded_x1(x_at(j)));
    }
    for (; k < 200; ++k) {  // 200 ms: the estimate has settled on the 20 mm/s
      t = w.tick(x_at(k), 10e-3);
      const double y = mine.update(decoded_x1(x_at(k)));
      repeated.update(decoded_x1(x_at(k)));
      CHECK(t.ctrl.x2_hat == y);
    }
    for (int j = 0; j < g; ++j, ++k) {
      w.tick(x_at(k), 10e-3, false);
      repeated.update(decoded_x1(x_at(199)));  // what the old node fed
    }
    if (g > 2) mine = VelocityFilter(w.n.config().controller.filter_pole, 1e-3);
    t = w.tick(x_at(k), 10e-3);
    const double y = mine.update(decoded_x1(x_at(k)));
    const double y_rep = repeated.update(decoded_x1(x_at(k)));
    CHECK(!t.safe);
    CHECK(t.ctrl.x2_hat == y);
    // The two differ by far more than rounding (measured: 1e-5 m/s and more), so this test
    // tells them apart.
    std::printf("g %d: x2_hat %.9g, repeated sample %.9g\n", g, t.ctrl.x2_hat, y_rep);
    CHECK(std::fabs(y - y_rep) > 1e-6);
    if (g > 2) CHECK(t.ctrl.x2_hat == 0.0);
  }
}

TEST_CASE("loop overrun: one closed gap tick, the controller restarts, the next tick acts") {
  Warm w;
  auto x_at = [](std::int64_t now) { return 3e-3 + 20e-6 * double(now / kMs); };  // 20 mm/s
  ControllerTick t;
  for (int i = 0; i < 150; ++i) t = w.tick(x_at(w.now), 10e-3);
  CHECK(t.cmd.supply);
  CHECK(t.ctrl.x2_hat > 10e-3);  // the filter tracks the motion
  w.n.on_timing(2500000, 3);     // the loop missed 3 periods
  t = w.tick(x_at(w.now), 10e-3);
  CHECK(closed(t));
  CHECK(!t.safe && t.active == 0);
  CHECK(t.ctrl.law == Law::Off && std::isnan(t.ctrl.x2_hat));
  CHECK(w.n.stats().gap_ticks == 1);
  // Next tick: the restarted filter primes at rest on the new sample, and the node acts.
  w.n.on_timing(0, 3);  // the same total: no new gap
  t = w.tick(x_at(w.now), 10e-3);
  CHECK(t.ctrl.x2_hat == 0.0);
  CHECK(t.cmd.supply);
  CHECK(w.n.stats().gap_ticks == 1);
  // The overrun is reported in the status frame.
  CHECK(faults_until_status(w) & fault::kOverrun);
  // A read backlog is a gap too.
  w.n.on_rx_backlog();
  CHECK(closed(w.tick()));
  CHECK(w.n.stats().gap_ticks == 2);
  CHECK(w.tick().cmd.supply);
}

TEST_CASE("a stall of the whole rig: the sample queued before it does not start the monitors' history") {
  // clutchd and the plant twin stall together mid-stroke (a starved emulator): clutchd's gap
  // tick reads the plant's last frame from before the stall, the twin then integrates the
  // stalled periods in one tick, and clutchd reads that frame in its next tick. The two
  // samples are 14 periods apart, not one: the monitors must not take them as consecutive
  // (they did, as in the VM run: PositionRate's acceleration bound tripped, latched, on the
  // deceleration after the catch-up's jump, and the step was never taken).
  for (int stalled : {0, 13}) {
    Bench b(default_config(1), plant_config(1));
    b.delay = 1;  // a frame is read in the controller's next tick
    int k = 0;
    while (b.plant.plant().state()(0) < 6e-3 && k++ < 2000) b.step(k < 100 ? 0.0 : 10e-3);
    CHECK(b.ticks.back().cmd.supply);  // mid-stroke, the supply open
    if (stalled > 0) {
      b.now += stalled * kMs;
      const double before = b.plant.plant().state()(0);
      const TxFrame caught_up = b.plant.tick(b.now, stalled + 1);
      const double jump = b.plant.plant().state()(0) - before;
      std::printf("whole-rig stall: the twin moved %.3f mm in one frame from %.3f mm\n", jump * 1e3, before * 1e3);
      CHECK(jump > 2.4e-3);  // 14 periods of stroke in one frame (the VM run: 2.7 mm)
      b.ctrl.on_timing(stalled * kMs, std::uint64_t(stalled));
      feed(b.ctrl, b.pending_sensor, b.now);  // queued before the stall
      b.pending_sensor = caught_up;
      const ControllerTick t = b.ctrl.tick(b.now);
      CHECK(closed(t));  // the gap tick
      b.plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, b.now);
      b.now += kMs;
    }
    std::uint16_t active = 0;
    for (int i = 0; i < 600; ++i) active |= b.step(10e-3).active;
    CHECK((active & kRationalityFaults) == 0);
    CHECK(b.ctrl.stats().trips == 0);
    CHECK(std::fabs(b.plant.plant().state()(0) - 10e-3) < 0.4e-3);  // and the step is taken
    CHECK(b.ctrl.stats().gap_ticks == (stalled > 0 ? 1u : 0u));
  }
}

TEST_CASE("bus-off without CAN_ERR_RESTARTED clears after 10 sends and 10 received frames") {
  // `ip link set can0 down; ip link set can0 up` restarts the controller without a RESTARTED
  // error frame. The loop's TxOk after each send, and accepted frames, clear it.
  auto run = [](bool tx_ok, bool sensor, int ticks) {
    Warm* w = new Warm();
    w->warm_up();
    w->n.on_bus_event(BusEvent::BusOff);
    ControllerTick t;
    int back = -1;
    for (int i = 0; i < ticks; ++i) {
      t = w->tick(5e-3, 10e-3, sensor);
      w->n.on_bus_event(tx_ok ? BusEvent::TxOk : BusEvent::TxFailed);
      if (!t.safe && back < 0) back = i;
      if (i == 0) CHECK(t.safe && (t.active & fault::kCanBusOff));
    }
    const std::uint64_t cleared = w->n.stats().bus_off_cleared;
    const bool bus_off_now = (t.active & fault::kCanBusOff) != 0;
    delete w;
    struct R { int back; std::uint64_t cleared; bool bus_off_now; };
    return R{back, cleared, bus_off_now};
  };
  const auto ok = run(true, true, 40);
  CHECK(ok.cleared == 1);
  CHECK(!ok.bus_off_now);
  // 10 frames and 10 sends (ticks 0..9: the 10th send clears it after tick 9), then the next
  // 10 ms reference: acting again within 10..20 ticks.
  CHECK(ok.back >= 10);
  CHECK(ok.back <= 21);
  // Sends queued but nothing received: still bus-off (a controller off the bus queues frames).
  // The sensor timeout trips as well here; the bus-off stays.
  const auto no_rx = run(true, false, 40);
  CHECK(no_rx.cleared == 0 && no_rx.bus_off_now);
  // Frames received but every send fails: still bus-off.
  const auto no_tx = run(false, true, 40);
  CHECK(no_tx.cleared == 0 && no_tx.bus_off_now);
}

TEST_CASE("configuration: bad values throw before any member is built from them") {
  auto message = [](const ControllerNodeConfig& c) -> std::string {
    try {
      ControllerNode n(c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  auto starts = [](const std::string& s, const std::string& p) { return s.compare(0, p.size(), p) == 0; };
  ControllerNodeConfig c = default_config();
  for (const double bad : {double(NAN), 1e300, -1.0, double(INFINITY)}) {
    c = default_config();
    c.sensor_timeout = bad;
    CHECK(starts(message(c), "sensor_timeout must be"));
    c = default_config();
    c.reference_timeout = bad;
    CHECK(starts(message(c), "reference_timeout must be"));
  }
  // The node's own message (with the "controller." prefix), not the Controller constructor's.
  c = default_config();
  c.controller.gains.k = -1;
  CHECK(starts(message(c), "controller.gains.k "));
  c = default_config();
  c.stale_hold_ticks = 5;  // the 5 ms timeout would trip before the valves close
  CHECK(starts(message(c), "stale_hold_ticks must be in 0..4"));
  c.stale_hold_ticks = 4;
  CHECK(message(c).empty());
  c.stale_hold_ticks = -1;
  CHECK(starts(message(c), "stale_hold_ticks"));
  c = default_config();
  c.sensor_timeout = 1e-3;
  c.stale_hold_ticks = 0;
  CHECK(message(c).empty());
}

TEST_CASE("configuration: plausible ranges must lie strictly inside the coded ranges") {
  // Coded: position -2 .. 30.767 mm (sensor and reference), pressure 0 .. 20.97150 bar.
  const double pos_min = can::sig::kSnsPosition.minimum() * 1e-3;
  const double pos_max = can::sig::kSnsPosition.maximum() * 1e-3;
  const double p_max = can::sig::kSnsPressure.maximum() * 1e5;
  CHECK_CLOSE(pos_min, -2e-3, 0, 1e-12);
  CHECK_CLOSE(pos_max, 30.767e-3, 0, 1e-12);
  CHECK_CLOSE(p_max, 20.9715e5, 0, 1e-6);
  struct Case { const char* key; double ControllerParams::*field; double at_edge, inside; };
  const Case cases[] = {{"controller.x1_meas_min", &ControllerParams::x1_meas_min, pos_min, pos_min + 1e-6},
                        {"controller.x1_meas_max", &ControllerParams::x1_meas_max, pos_max, pos_max - 1e-6},
                        {"controller.p_meas_min", &ControllerParams::p_meas_min, 0.0, 1.0},
                        {"controller.p_meas_max", &ControllerParams::p_meas_max, p_max, p_max - 1.0}};
  for (const Case& k : cases) {
    ControllerNodeConfig c = default_config();
    c.controller.*k.field = k.at_edge;
    CHECK(c.controller.validate().empty());  // the controller alone would take it
    const std::string e = c.validate();
    CHECK(e.compare(0, std::strlen(k.key) + 1, std::string(k.key) + " ") == 0);
    c.controller.*k.field = k.inside;
    CHECK(c.validate().empty());
  }
  ControllerNodeConfig c = default_config();
  c.controller.model.x1_max = pos_max;
  CHECK(c.validate().compare(0, 24, "controller.model.x1_max ") == 0);
  c.controller.model.x1_max = pos_max - 1e-6;
  CHECK(c.validate().empty());
  // What the check is for: at the widest accepted range a sensor beyond the coded range (30
  // bar, -9 mm) arrives saturated at the edge and is still refused.
  c = default_config();
  c.controller.p_meas_max = p_max - 1.0;
  c.controller.x1_meas_min = pos_min + 1e-6;
  for (const auto& bad : {std::pair<double, double>{5e-3, 30e5}, std::pair<double, double>{-9e-3, kP}}) {
    Warm w(c);
    w.warm_up();
    CHECK(!w.tick().safe);
    w.p = bad.second;
    const ControllerTick t = w.tick(bad.first, 10e-3);
    CHECK(t.safe);
    CHECK(t.active & (bad.second > 20e5 ? fault::kBadPressure : fault::kBadPosition));
  }
}

namespace {
can::LoadEstimateFrame load_of(const TxFrame& f) {
  can::LoadEstimateFrame e;
  CHECK(can::decode(f.data, f.dlc, e) == can::DecodeStatus::Ok);
  return e;
}
ControllerNodeConfig robust_config(int valveset = 1) {
  ControllerNodeConfig c;
  c.controller = valveset_controller(valveset, ControllerType::Robust);
  return c;
}
}  // namespace

TEST_CASE("controller IV on the node: its type, Settling and Holding, the load estimate frame") {
  Bench b(robust_config(), plant_config(1, true));
  int statuses = 0, loads = 0, settling = 0, holding = 0;
  can::LoadEstimateFrame last{};
  for (int k = 0; k < 4000; ++k) {
    const ControllerTick t = b.step(k < 2000 ? 10e-3 : 4e-3);
    CHECK(t.has_load == t.has_status);
    if (!t.has_status) continue;
    ++statuses;
    const can::StatusFrame s = status_of(t.status);
    CHECK(s.controller_type == can::TypeCode::Robust);
    settling += s.off_reason == can::OffReasonCode::Settling;
    holding += s.off_reason == can::OffReasonCode::Holding;
    CHECK(t.load.id == can::kLoadEstimateId);
    last = load_of(t.load);
    CHECK(last.counter == loads % 15);
    ++loads;
  }
  CHECK(statuses == 400 && loads == 400);
  CHECK(settling > 0 && holding > 0);
  // It learned at rest points, and the frame says what the node's estimate is.
  const LoadEstimate L = b.ctrl.load_estimate();
  CHECK(L.updates >= 2);
  CHECK(last.updates == (L.updates > 15 ? 15 : L.updates));
  CHECK_CLOSE(last.Kl_n, L.Kl, 0, 4.0 + 1e-9);
  CHECK_CLOSE(last.Ml_n_per_m, L.Ml, 0, 100.0 + 1e-9);
  CHECK_CLOSE(last.Ll_per_m, L.Ll, 0, 2.0 + 1e-9);
  CHECK_CLOSE(last.Fc_n, L.Fc, 0, 1.0 + 1e-9);
  CHECK(last.mode == can::RobustModeCode::Hold || last.mode == can::RobustModeCode::Settle);
  // The end position is IV's: within its coarse tolerance of the target (no dead band).
  double x1 = b.plant.plant().state()(0);
  CHECK(std::fabs(x1 - 4e-3) < 0.4e-3);
}

TEST_CASE("type requests 4, 5, 6 select IV, PID, SMC; the load frame only while IV is active") {
  Warm w;  // configured III
  w.warm_up();
  const can::TypeCode want[] = {can::TypeCode::Robust, can::TypeCode::Pid, can::TypeCode::Smc,
                                can::TypeCode::Robust, can::TypeCode::Combined};
  for (const can::TypeCode t : want) {
    while (((w.now / kMs) % 10) != 0) w.tick();
    feed(w.n, w.tcu.reference(10e-3, true, t), w.now);
    w.n.tick(w.now);
    w.now += kMs;
    CHECK(w.n.active_type() == t);
    int loads = 0, statuses = 0;
    for (int i = 0; i < 30; ++i) {
      const ControllerTick k = w.tick();
      loads += k.has_load;
      statuses += k.has_status;
      if (k.has_status) CHECK(status_of(k.status).controller_type == t);
    }
    CHECK(statuses == 3);
    CHECK(loads == (t == can::TypeCode::Robust ? 3 : 0));
  }
  CHECK(w.n.stats().robust_ticks > 60);
}

TEST_CASE("IV's load estimate: set from a saved one, kept across gap ticks, recoveries and switches") {
  ControllerNodeConfig c = robust_config(2);
  ControllerNode probe(c);
  const LoadEstimate preset = probe.load_estimate();
  CHECK_CLOSE(preset.Kl, c.controller.model.Kl, 0, 0);
  CHECK(preset.updates == 0);
  Warm w(c);
  LoadEstimate saved{1.2 * c.controller.model.Kl, 0.5 * c.controller.model.Ml, 1.3 * c.controller.model.Ll,
                     42.0, 0.0, 17};
  w.n.set_load_estimate(saved);
  const auto same = [&](const LoadEstimate& L) {
    CHECK_CLOSE(L.Kl, saved.Kl, 0, 0);
    CHECK_CLOSE(L.Ml, saved.Ml, 0, 0);
    CHECK_CLOSE(L.Ll, saved.Ll, 0, 0);
    CHECK_CLOSE(L.Fc, saved.Fc, 0, 0);
    CHECK(L.updates == saved.updates);
  };
  same(w.n.load_estimate());
  // Start-up recovery restarts the controller; a gap tick too: the estimate stays. (Once it
  // runs, IV may learn from a rest of the constant sensor values: it goes on from the saved
  // estimate, never from the preset's.)
  for (int i = 0; i < 5; ++i) w.tick(5e-3, 5e-3, false);  // no sensor: safe
  same(w.n.load_estimate());
  for (int i = 0; i < 40; ++i) w.tick(5e-3, 5e-3);
  CHECK(!w.n.safe());
  CHECK(w.n.load_estimate().updates >= saved.updates);
  const LoadEstimate held = w.n.load_estimate();
  w.n.on_rx_backlog();
  w.tick(5e-3, 5e-3);
  CHECK(w.n.stats().gap_ticks == 1 && w.n.stats().recoveries >= 1);
  const LoadEstimate after_gap = w.n.load_estimate();
  CHECK(after_gap.Kl == held.Kl && after_gap.Ml == held.Ml && after_gap.Ll == held.Ll &&
        after_gap.Fc == held.Fc && after_gap.updates == held.updates);
  saved = held;  // what the frame and the later checks carry
  // The load frame carries it.
  can::LoadEstimateFrame e{};
  for (int i = 0; i < 10; ++i) {
    const ControllerTick t = w.tick(5e-3, 5e-3);
    if (t.has_load) e = load_of(t.load);
  }
  CHECK(e.updates == 15);  // 17 saturates
  CHECK_CLOSE(e.Kl_n, saved.Kl, 0, 4.0 + 1e-9);
  CHECK_CLOSE(e.Fc_n, saved.Fc, 0, 1.0 + 1e-9);  // 2 N per bit
  // Out of range: clamped into IV's projection, never taken as it is.
  w.n.set_load_estimate(LoadEstimate{1e9, -5.0, 1.0, 1e9, 0.0, -3});
  const LoadRange r = load_range(c.controller.model, c.controller.robust);
  const LoadEstimate L = w.n.load_estimate();
  CHECK_CLOSE(L.Kl, r.hi.Kl, 0, 0);
  CHECK_CLOSE(L.Ml, r.lo.Ml, 0, 0);
  CHECK_CLOSE(L.Ll, r.lo.Ll, 0, 0);
  CHECK_CLOSE(L.Fc, r.hi.Fc, 0, 0);
  CHECK(L.updates == 0);
}

TEST_CASE("every type's parameters are checked: the node builds all six") {
  ControllerNodeConfig c = default_config();  // III configured
  c.controller.robust.fine_tol = -1.0;
  CHECK(c.validate().rfind("controller.robust.fine_tol must be in (0, 0.1] m", 0) == 0);
  c = default_config();
  c.controller.pid.frame = 0;
  CHECK(c.validate().rfind("controller.pid.frame", 0) == 0);
  c = default_config();
  c.ids.load_estimate = c.ids.status;
  CHECK(c.validate() == "the six CAN IDs must differ");
}

TEST_MAIN()

TEST_CASE("run_node_loop: the TCU acknowledges a latched trip, so the next fault trips again") {
  // A 5 mm position offset for 1 s: its step on at 2 s and its step back at 3 s are each a
  // PositionRate jump (docs/SAFETY.md, row 6: latched until enable 0 -> 1). The loop's TCU sends
  // enable = 0 from the reference after a latched trip, so the step back is a trip of its own;
  // unacknowledged, the first latch would hold to the end and hide it.
  PlantNodeConfig pc = plant_config(1);
  PlantFault f;
  f.kind = PlantFaultKind::PositionOffset;
  f.start = 2.0 - 0.5e-3;
  f.duration = 1.0;
  f.value = 5e-3;
  pc.faults.push_back(f);
  std::vector<double> ref(5000, 5e-3);
  for (int k = 0; k < 500; ++k) ref[std::size_t(k)] = 0.0;
  const NodeLoopResult r = run_node_loop(default_config(1), pc, ChangeSchedule{}, ref.data(), ref.size());
  CHECK(r.trips >= 2 && r.trip_log.size() == r.trips);
  if (!r.trip_log.empty()) {
    CHECK(r.trip_log.front().tick >= 2000 && r.trip_log.front().tick <= 2020);
    CHECK((r.trip_log.front().faults & can::fault::kPositionRate) != 0);
    CHECK(r.trip_log.back().tick >= 3000 && r.trip_log.back().tick <= 3020);
    CHECK((r.trip_log.back().faults & can::fault::kPositionRate) != 0);
  }
}

TEST_CASE("enable = 0 closes through the valve limits: enabled again, no minimum on time holds open what it closed") {
  // The disable closes the valves at once, whatever min_on says (the fail-safe close), and the
  // limits record that close: enabled again at the target, the supply it closed stays closed. A
  // limiter that missed the close would still count the supply open since 10 ticks, and hold it
  // open for the rest of its 15 ms minimum on time.
  ControllerNodeConfig c = default_config();
  c.controller.timing.min_on = 15e-3;
  Warm w(c);
  w.warm_up();
  for (int i = 0; i < 30; ++i) w.tick(10e-3, 10e-3);
  CHECK(!w.tick(10e-3, 10e-3).cmd.supply);  // at the target: closed
  while (((w.now / kMs) % 10) != 0) w.tick(10e-3, 10e-3);
  CHECK(w.tick(5e-3, 10e-3).cmd.supply);  // a new reference 10 mm, the position 5 mm: opened
  ControllerTick t;
  for (int i = 1; i < 10; ++i) t = w.tick(5e-3, 10e-3);
  CHECK(t.cmd.supply && t.enabled);  // open for 10 ticks, less than min_on
  t = w.tick(5e-3, 10e-3, true, /*enable=*/false);
  CHECK(!t.enabled && !t.safe && closed(t));  // closed at once
  for (int i = 1; i < 10; ++i) CHECK(closed(w.tick(5e-3, 10e-3, true, false)));
  for (int i = 0; i < 10; ++i) {
    t = w.tick(5e-3, 5e-3);  // enabled again, at the target
    CHECK(t.enabled && !t.safe);
    CHECK(!t.cmd.supply && !valves_of(t.valve).supply);
  }
}

TEST_CASE("run_node_loop counts each trip by the monitor that set it, as its trip log marks them") {
  // The truck with its pressure reading ramping +0.3 bar/s from a step 3 -> 12 mm on (the fault
  // matrix's row: the tracking monitor's creep rule trips), and the paper plant at rest at 5 mm
  // with its position reading drifting +1 mm/s (the slow-drift monitor). Each latched trip is
  // acknowledged by the loop's TCU, so the fault trips again; every trip is in the log (< 64).
  for (int which = 0; which < 2; ++which) {
    const bool truck = which == 0;
    PlantNodeConfig pc;
    pc.plant = valveset_plant(1, truck ? PlantPreset::Truck : PlantPreset::Paper);
    pc.plant.x1_noise = 5e-6;
    pc.plant.p_noise = 200.0;
    pc.plant.seed = 7;
    PlantFault f;
    f.kind = truck ? PlantFaultKind::PressureDrift : PlantFaultKind::PositionDrift;
    f.start = 0.8 - 1e-3;
    f.duration = 10.0;
    f.value = truck ? 0.3e5 : 1e-3;
    pc.faults.push_back(f);
    std::vector<double> ref(6000, truck ? 12e-3 : 5e-3);
    for (std::size_t k = 0; k < 800; ++k) ref[k] = truck ? 3e-3 : 5e-3;
    const NodeLoopResult r = run_node_loop(default_config(1), pc, ChangeSchedule{}, ref.data(), ref.size());
    std::uint64_t tracking = 0, drift = 0;
    for (const NodeLoopTrip& t : r.trip_log) tracking += t.tracking, drift += t.drift;
    CHECK(r.trips >= 1 && r.trip_log.size() == r.trips);
    CHECK(truck ? tracking >= 1 : drift >= 1);
    CHECK(r.tracking_trips == tracking);
    CHECK(r.drift_trips == drift);
  }
}

TEST_CASE("the tracking monitor judges only an enabled node: a piston moving away from a target it was told to leave trips nothing") {
  // With enable = 0 the node closes the valves and the TCU has the clutch: the target in the
  // disabled frames is no target the node pursues, so the tracking monitor does not judge (it
  // restarts on every such tick). Readings of a piston that, disabled, rises from the 10 mm
  // target at 2 mm/s for 1.5 s (four times the creep rule's 0.5 mm/s, over three of its 0.4 s
  // windows), its pressure falling so that p V(x1) stays (no air moves with the valves closed:
  // the rationality monitors see nothing; the slow-drift monitor, which judges a closed-valve
  // drift of the air whatever the target, is off here). The monitor itself, given the same
  // readings, target and closed valves, trips on them (the check at the end): it is the gate on
  // an enabled node that keeps them from being judged.
  ControllerNodeConfig c = default_config();
  c.drift.enabled = false;
  const ActuatorModel& m = c.controller.model;
  const double x3 = kP * m.V(10e-3);  // the air [Pa m^3], constant
  auto x1_at = [](int k) { return k >= 1000 ? 10e-3 + 2e-3 * (k - 1000) * 1e-3 : 10e-3; };
  // A little noise on both readings (deterministic), so that no reading is a stuck one.
  auto wobble = [](int k) { return ((k * 7919) % 13 - 6) / 6.0; };
  auto p_at = [&](int k) { return x3 / m.V(x1_at(k)) + 100.0 * wobble(k); };
  ControllerNode n(c);
  Sender sns, tcu;
  std::int64_t now = 0;
  bool safe_while_rising = false, enabled_while_rising = false;
  for (int k = 0; k < 2500; ++k) {
    feed(n, sns.sensor(x1_at(k) + 2e-6 * wobble(k), p_at(k)), now);
    if (k % 10 == 0) feed(n, tcu.reference(10e-3, k < 1000), now);
    const ControllerTick t = n.tick(now);
    now += kMs;
    if (k > 100 && k < 1000) CHECK(!t.safe && t.enabled);   // warm, at the target: acting
    if (k >= 1010) safe_while_rising |= t.safe, enabled_while_rising |= t.enabled;
  }
  CHECK(!enabled_while_rising);
  CHECK(!safe_while_rising);
  CHECK(n.stats().tracking_trips == 0u);
  TrackingMonitor mon(c.tracking, c.rationality, c.controller);
  int first = -1;
  for (int k = 0; k < 2500 && first < 0; ++k)
    if (mon.tick(x1_at(k) + 2e-6 * wobble(k), p_at(k), 10e-3, false, false)) first = k;
  CHECK(first >= 1500 && first < 1600);  // five quarters (0.5 s) into the rise, then its confirmation
}
