// Rationality monitoring (docs/SAFETY.md): sensor faults in valid frames (right counter and
// CRC) detected in closed loop against the plant node within 20 ms, no false trip over the
// evaluation plants with noise and load errors and random clutch sequences, no allocation.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "node/node_loop.hpp"
#include "node_helpers.hpp"
#include "plant/truck.hpp"

using namespace helpers;
namespace fault = can::fault;

namespace {

// A deterministic generator of the test's own (splitmix64), the same on every platform.
struct TestRng {
  std::uint64_t s;
  double uniform(double lo, double hi) {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return lo + (hi - lo) * static_cast<double>(z >> 11) * 0x1.0p-53;
  }
};

enum class Inject { None, PositionStuck, PressureStuck, PositionJump, PressureJump, Constant };
const char* name(Inject i) {
  switch (i) {
    case Inject::None: return "none";
    case Inject::PositionStuck: return "position stuck";
    case Inject::PressureStuck: return "pressure stuck";
    case Inject::PositionJump: return "position jump";
    case Inject::PressureJump: return "pressure jump";
    case Inject::Constant: return "forged constant reading";
  }
  return "?";
}

ControllerNodeConfig monitored(int valveset) {
  ControllerNodeConfig c = default_config(valveset);
  c.rationality.enabled = true;
  return c;
}

// The node configured for the valves it drives: the command pipelines from the plant's dead
// time and valve delays and the sample's delay (the defaults are valveset 2's realistic valves
// with a delay of one tick).
ControllerNodeConfig monitored(int valveset, const PlantNodeConfig& p, int delay) {
  ControllerNodeConfig c = monitored(valveset);
  const PlantParams& q = p.plant;
  const double open = q.dead_time + std::max(q.supply_open_delay, q.exhaust_open_delay);
  const double close = q.dead_time + std::max(q.supply_close_delay, q.exhaust_close_delay);
  c.rationality.open_pipeline_ticks = static_cast<int>(std::ceil(open / q.period - 1e-9)) + delay;
  c.rationality.close_pipeline_ticks = static_cast<int>(std::ceil(close / q.period - 1e-9)) + delay + 1;
  return c;
}

PlantNodeConfig noisy_plant(int valveset, PlantPreset preset, std::uint64_t seed) {
  PlantNodeConfig p;
  p.plant = valveset_plant(valveset, preset);
  p.plant.x1_noise = 5e-6;  // the evaluation's noise (python/harness/clutchctl/evaluate.py)
  p.plant.p_noise = 200.0;
  p.plant.seed = seed;
  return p;
}

// The closed loop through the two nodes, the sensor frame rewritten in between by a faulty
// sensor that still numbers and protects its frames correctly.
struct Loop {
  ControllerNode ctrl;
  PlantNode plant;
  Sender tcu;
  std::int64_t now = 0;
  long k = 0;
  int delay = 0;  // ticks from the plant's sample to the controller (0 or 1)
  Inject inject = Inject::None;
  double frozen_x1 = 0, frozen_p = 0;
  TestRng rng{12345};
  can::SensorFrame last{};
  TxFrame pending{};
  bool have_pending = false;

  Loop(const ControllerNodeConfig& c, const PlantNodeConfig& p) : ctrl(c), plant(p) {}

  void start(Inject i) {
    inject = i;
    frozen_x1 = last.x1_m;  // the last reading sent, frozen
    frozen_p = last.p_pa;
  }

  void corrupt(TxFrame& s) {
    can::SensorFrame f;
    can::decode(s.data, s.dlc, f);
    if (inject == Inject::None) {
      last = f;
      return;
    }
    switch (inject) {
      case Inject::PositionStuck: f.x1_m = frozen_x1; break;
      case Inject::PressureStuck: f.p_pa = frozen_p; break;
      case Inject::Constant: f.x1_m = frozen_x1, f.p_pa = frozen_p; break;
      case Inject::PositionJump: f.x1_m = rng.uniform(0.0, 25e-3); break;
      case Inject::PressureJump: f.p_pa = rng.uniform(1.0e5, 9.5e5); break;
      case Inject::None: break;
    }
    can::encode(f, s.data);
  }

  ControllerTick step(double ref, can::TypeCode type = can::TypeCode::Unspecified) {
    TxFrame s = plant.tick(now, now == 0 ? 0 : 1);
    corrupt(s);
    if (delay == 0) {
      feed(ctrl, s, now);
    } else {
      if (have_pending) feed(ctrl, pending, now);
      pending = s;
      have_pending = true;
    }
    if (k % 10 == 0) feed(ctrl, tcu.reference(ref, true, type), now);
    const ControllerTick t = ctrl.tick(now);
    plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
    now += kMs;
    ++k;
    return t;
  }
};

// The expected bits of each injected fault (a stuck reading may also fail the air balance as
// a whole, which names it as well).
std::uint16_t expected(Inject i) {
  switch (i) {
    case Inject::PositionStuck: return fault::kPositionStuck;
    case Inject::PressureStuck: return fault::kPressureStuck | fault::kModelInconsistent;
    case Inject::PositionJump: return fault::kPositionRate;
    case Inject::PressureJump: return fault::kPressureRate;
    case Inject::Constant: return fault::kPositionStuck | fault::kPressureStuck;
    case Inject::None: return 0;
  }
  return 0;
}

// Ticks from the onset (at a reference step from 2 mm to `to`, so the valves move air) to the
// first tick that reports a rationality fault; -1 if none within 200 ms.
struct Detection {
  int ticks = -1;
  std::uint16_t bits = 0;
  bool safe = false;
};
Detection detect(int valveset, PlantPreset preset, Inject inj, double to, int delay) {
  const PlantNodeConfig pc = noisy_plant(valveset, preset, 3);
  Loop l(monitored(valveset, pc, delay), pc);
  l.delay = delay;
  for (int i = 0; i < 800; ++i) l.step(2e-3);
  l.start(inj);
  Detection d;
  for (int i = 0; i < 200; ++i) {
    const ControllerTick t = l.step(to);
    if (t.active & kRationalityFaults) {
      d.ticks = i;
      d.bits = t.active & kRationalityFaults;
      d.safe = t.safe;
      break;
    }
  }
  return d;
}

}  // namespace

TEST_CASE("each sensor fault in valid frames is detected within 20 ms and trips the safe state") {
  const Inject faults[] = {Inject::PositionStuck, Inject::PressureStuck, Inject::PositionJump,
                           Inject::PressureJump, Inject::Constant};
  const PlantPreset presets[] = {PlantPreset::Paper, PlantPreset::Realistic, PlantPreset::Truck};
  int worst[6] = {0, 0, 0, 0, 0, 0};
  for (const Inject inj : faults)
    for (int vs : {1, 2})
      for (const PlantPreset pr : presets)
        for (int delay : {0, 1})
          for (double to : {12e-3, 20e-3}) {
            const Detection d = detect(vs, pr, inj, to, delay);
            if (d.ticks < 0 || d.ticks > 20 || !(d.bits & expected(inj)) || !d.safe)
              std::printf("  %s, valveset %d, plant %d, delay %d, step to %.0f mm: %d ticks, bits 0x%04x\n",
                          name(inj), vs, static_cast<int>(pr), delay, to * 1e3, d.ticks, d.bits);
            CHECK(d.ticks >= 0);
            CHECK(d.ticks <= 20);  // within 20 ms of the onset
            CHECK(d.bits & expected(inj));
            CHECK(d.safe);
            int& w = worst[static_cast<int>(inj)];
            if (d.ticks > w) w = d.ticks;
          }
  for (const Inject inj : faults)
    std::printf("  %-24s detected within %d ticks (worst case)\n", name(inj), worst[static_cast<int>(inj)]);
}

TEST_CASE("a latched rationality fault holds the safe state until the TCU sends enable = 0") {
  Loop l(monitored(1), noisy_plant(1, PlantPreset::Paper, 5));
  for (int i = 0; i < 800; ++i) l.step(2e-3);
  l.start(Inject::PositionJump);
  for (int i = 0; i < 30; ++i) l.step(12e-3);
  l.inject = Inject::None;  // the sensor is fine again: the fault stays until acknowledged
  ControllerTick t{};
  for (int i = 0; i < 300; ++i) t = l.step(12e-3);
  CHECK(t.safe);
  CHECK(t.active & fault::kPositionRate);
  for (int i = 0; i < 20; ++i) feed(l.ctrl, l.tcu.reference(12e-3, false), l.now), t = l.step(12e-3);
  for (int i = 0; i < 100; ++i) t = l.step(12e-3);
  CHECK(!t.safe);
  CHECK(!(t.active & kRationalityFaults));
}

// One random clutch sequence as in python/harness/clutchctl/evaluate.py (random_steps): 0.5 s
// at 0, then dwells of 0.3-1 s at targets, 60 % in the engage area [3, 7] mm, the rest over
// [0, 20] mm, successive targets at least 0.5 mm apart.
struct Sequence {
  TestRng rng;
  double x = 0.0;
  long until = 500;
  double at(long k) {
    while (k >= until) {
      double target;
      do {
        target = rng.uniform(0, 1) < 0.6 ? rng.uniform(3e-3, 7e-3) : rng.uniform(0.0, 20e-3);
      } while (std::fabs(target - x) < 0.5e-3);
      x = target;
      until += static_cast<long>(rng.uniform(300, 1000));
    }
    return x;
  }
};

TEST_CASE("no false trip: plants, load errors, noise, random sequences, fitted and default pipelines "
          "(2 x 10 simulated minutes; CLUTCHCTL_RATIONALITY_HOUR=1: 2 x one hour)") {
  const bool hour = std::getenv("CLUTCHCTL_RATIONALITY_HOUR") != nullptr;
  const struct { char p; double f; } loads[] = {{' ', 1.0}, {'K', 0.8}, {'K', 1.2}, {'M', 0.8},
                                                {'M', 1.2}, {'L', 0.8}, {'L', 1.2}};
  const PlantPreset presets[] = {PlantPreset::Paper, PlantPreset::Realistic, PlantPreset::Truck};
  const can::TypeCode types[] = {can::TypeCode::Combined, can::TypeCode::Robust, can::TypeCode::Global,
                                 can::TypeCode::Pid, can::TypeCode::Smc, can::TypeCode::Local};
  // 42 cases with the pipelines fitted to the plant, 42 with the defaults: 2 x 10.5 min, or
  // 2 x one hour.
  const long per_case = hour ? 86000 : 15000;
  long cases = 0, ticks = 0, false_trips = 0;
  std::uint16_t seen = 0;
  double worst_innov = 0;  // the x3 observer's largest |innovation| [J]
  double min_tank = 1.0;   // the truck tank's lowest pressure, of model.PS
  double worst_drift = 0;  // the slow-drift CUSUM's largest value, of its threshold
  double worst_track = 0;  // the tracking monitor's longest episode, of its limit
  double worst_creep = 0;  // its largest creep (smallest quarter's growth), of the creep threshold
  double worst_force = 0;  // its largest force creep, of that rule's threshold
  long tracking_losses = 0;  // tracking trips with the real piston > 2 mm off its target
  for (bool defaults : {false, true})
  for (int vs : {1, 2})
    for (const PlantPreset pr : presets)
      for (const auto& ld : loads) {
        PlantNodeConfig pc = noisy_plant(vs, pr, 100 + static_cast<std::uint64_t>(cases));
        ActuatorModel& m = pc.plant.model;
        if (ld.p == 'K') m.Kl *= ld.f;
        if (ld.p == 'M') m.Ml *= ld.f;
        if (ld.p == 'L') m.Ll *= ld.f;
        const int delay = static_cast<int>(cases % 2);
        // Every other case with clutchd's defaults (the pipelines not fitted to the plant).
        Loop l(defaults ? monitored(vs) : monitored(vs, pc, delay), pc);
        l.delay = delay;
        Sequence seq{TestRng{static_cast<std::uint64_t>(cases) + 1}};
        const can::TypeCode type = types[cases % 6];
        // A tracking trip with the real piston more than 2 mm (the bound) off its target
        // is a real loss of tracking, not a false alarm: counted and printed apart.
        std::uint64_t tracking_before = 0, losses = 0;
        for (long k = 0; k < per_case; ++k) {
          l.step(seq.at(k), type);
          const double ps = l.plant.plant().supply_pressure() / pc.plant.model.PS;
          if (ps < min_tank) min_tank = ps;
          if (l.ctrl.stats().tracking_trips != tracking_before) {
            tracking_before = l.ctrl.stats().tracking_trips;
            const double off = std::fabs(l.plant.plant().state()(0) - seq.at(k));
            const TrackingMonitor::Rule rule = l.ctrl.tracking().last_rule();
            std::printf("  tracking trip: valveset %d, plant %d, load %c x%.1f, type %d (TypeCode: 1 = I, 3 = III): "
                        "the real piston %.2f mm at a %.2f mm target, %s rule, %s\n", vs, static_cast<int>(pr), ld.p,
                        ld.f, static_cast<int>(type), l.plant.plant().state()(0) * 1e3, seq.at(k) * 1e3,
                        rule == TrackingMonitor::Rule::Force ? "force creep"
                        : rule == TrackingMonitor::Rule::Creep ? "creep" : "stroke",
                        off > 2e-3 ? "a real loss of tracking" : "FALSE (within 2 mm)");
            if (off > 2e-3) ++losses, ++tracking_losses;
          }
        }
        const ControllerNodeStats& st = l.ctrl.stats();
        // The start is the one entry into the safe state that is no trip; every other trip is false.
        if (st.trips != losses || ((st.faults_ever & kRationalityFaults) && losses == 0)) {
          std::printf("  false trip: %s, valveset %d, plant %d, load %c x%.1f, type %d: trips %llu, faults 0x%04x\n",
                      defaults ? "default pipelines" : "fitted pipelines", vs, static_cast<int>(pr), ld.p, ld.f,
                      static_cast<int>(type),
                      static_cast<unsigned long long>(st.trips), st.faults_ever);
          false_trips += static_cast<long>(st.trips - losses) + ((st.faults_ever & kRationalityFaults) ? 1 : 0);
        }
        seen |= st.faults_ever;
        if (l.ctrl.rationality().max_innovation() > worst_innov) worst_innov = l.ctrl.rationality().max_innovation();
        worst_drift = std::max(worst_drift, l.ctrl.drift().max_ratio());
        worst_track = std::max(worst_track, l.ctrl.tracking().max_ratio());
        if (losses == 0) worst_creep = std::max(worst_creep, l.ctrl.tracking().max_creep_ratio());
        if (losses == 0) worst_force = std::max(worst_force, l.ctrl.tracking().max_force_ratio());
        CHECK(st.drift_trips == 0);
        ticks += per_case;
        ++cases;
      }
  std::printf("  %ld cases, %.1f simulated minutes, false trips %ld, fault bits seen 0x%04x, "
              "largest observer innovation %.1f J (threshold %.0f J), lowest supply %.2f PS\n",
              cases, static_cast<double>(ticks) / 60000.0, false_trips, seen, worst_innov,
              RationalityParams{}.observer_threshold, min_tank);
  std::printf("  tracking: longest episode %.2f of its limit, largest creep %.2f and force creep %.2f of their "
              "thresholds (cases without a loss), %ld real losses of tracking (> 2 mm off); slow drift: largest CUSUM "
              "%.2f of its threshold\n",
              worst_track, worst_creep, worst_force, tracking_losses, worst_drift);
  CHECK(false_trips == 0);
  CHECK(ticks >= 2 * 600000);
}

// The wear of the evaluation's 'wear N' cells (python/harness/clutchctl/evaluate/matrix.py:
// WEAR_S, WEAR_END): linear over 20 minutes, Kl -25 %, Ll +15 %, capacities -20 %, closing
// delays +40 %.
ChangeSchedule wear_schedule() {
  ChangeSchedule s;
  s.add(0.0, PlantChange{});
  PlantChange end;
  end.Kl = 0.75, end.Ll = 1.15, end.supply_capacity = 0.8, end.exhaust_capacity = 0.8, end.close_delay = 1.4;
  s.add(1200.0, end);
  return s;
}

// The first trip at or after `from` [ticks] of a node loop's log (-1: none).
const NodeLoopTrip* first_trip(const NodeLoopResult& r, long from) {
  for (const NodeLoopTrip& t : r.trip_log)
    if (t.tick >= from) return &t;
  return nullptr;
}

TEST_CASE("a slow position-sensor drift (0.1 mm/s) against clutch wear: at rest, worked, on the wearing clutch") {
  const PlantPreset presets[] = {PlantPreset::Paper, PlantPreset::Truck};
  constexpr long kOnset = 5000, kDrift = 60000;  // the drift from 5 s on, for 60 s
  for (const PlantPreset pr : presets) {
    // 1. At rest at 5 mm (as fault matrix row 36, here for 60 s): the slow-drift monitor.
    // 2. Worked: the false-alarm run's random clutch sequence (dwells 0.3-1 s).
    // 3. The same on the clutch that wears (20 minutes), without and with the drift.
    for (int mode = 0; mode < 4; ++mode) {
      PlantNodeConfig pc = noisy_plant(1, pr, 41);
      const bool drift = mode != 3;
      if (drift) {
        PlantFault f;
        f.kind = PlantFaultKind::PositionDrift;
        f.start = double(kOnset - 1) * pc.plant.period;
        f.duration = double(kDrift) * pc.plant.period;
        f.value = 0.1e-3;
        pc.faults.push_back(f);
      }
      const long n = mode >= 2 ? 1200000 : kOnset + kDrift;
      std::vector<double> ref(static_cast<std::size_t>(n));
      Sequence seq{TestRng{7}};
      for (long k = 0; k < n; ++k) ref[static_cast<std::size_t>(k)] = mode == 0 ? (k < 500 ? 0.0 : 5e-3) : seq.at(k);
      const ChangeSchedule changes = mode >= 2 ? wear_schedule() : ChangeSchedule{};
      const NodeLoopResult r = run_node_loop(monitored(1), pc, changes, ref.data(), ref.size());
      const NodeLoopTrip* t = first_trip(r, drift ? kOnset : 0);
      const char* what[] = {"at rest at 5 mm", "worked (random sequence)", "worked, the clutch wearing",
                            "the clutch wearing, no drift (20 min)"};
      if (t)
        std::printf("  0.1 mm/s drift, plant %d, %s: first trip %.2f s after the onset (%s), the real piston %.2f mm "
                    "off its target then (faults 0x%04x); trips %llu (tracking %llu, drift %llu), drift CUSUM at most "
                    "%.2f of its threshold\n", static_cast<int>(pr), what[mode], double(t->tick - (drift ? kOnset : 0)) * 1e-3,
                    t->drift ? "slow drift" : t->tracking ? "tracking" : "other", std::fabs(t->x1 - t->x1_ref) * 1e3,
                    t->faults,
                    static_cast<unsigned long long>(r.trips), static_cast<unsigned long long>(r.tracking_trips),
                    static_cast<unsigned long long>(r.drift_trips), r.max_drift_ratio);
      else
        std::printf("  0.1 mm/s drift, plant %d, %s: no trip; drift CUSUM at most %.2f of its threshold\n",
                    static_cast<int>(pr), what[mode], r.max_drift_ratio);
      if (mode == 0) {  // at rest: told apart from wear within 3 s, the real piston within 0.1 mm
        CHECK(t != nullptr && t->drift && t->tick - kOnset <= 3000);
        if (t) CHECK(std::fabs(t->x1 - t->x1_ref) <= 0.1e-3);
      }
      if (mode == 1) {  // worked: the valves never stay closed long enough; stated, so that a change shows
        CHECK(r.drift_trips == 0);
      }
      if (mode == 3) {  // the wearing clutch alone never trips the slow-drift monitor
        CHECK(r.drift_trips == 0);
        CHECK(r.max_drift_ratio < 1.0);
      }
    }
  }
}

TEST_CASE("the slow-drift CUSUM does not accumulate honest noise: a 20-minute rest with leak_rate 0") {
  // With both valves closed the CUSUM adds the change of p V(x1) per sample, so it telescopes:
  // it is the reading's excursion from its lowest (highest) value since the valves closed, which
  // grows like the noise's extreme over the rest (sqrt(2 ln N) sigma), not like a random walk.
  double worst = 0;
  for (const PlantPreset pr : {PlantPreset::Paper, PlantPreset::Truck}) {
    const PlantNodeConfig pc = noisy_plant(1, pr, 11);
    std::vector<double> ref(1200000, 5e-3);
    for (int k = 0; k < 500; ++k) ref[static_cast<std::size_t>(k)] = 0.0;
    const NodeLoopResult r = run_node_loop(monitored(1), pc, ChangeSchedule{}, ref.data(), ref.size());
    std::printf("  20-minute rest at 5 mm, plant %d: trips %llu, drift CUSUM at most %.3f of its threshold\n",
                static_cast<int>(pr), static_cast<unsigned long long>(r.trips), r.max_drift_ratio);
    CHECK(r.trips == 0);
    worst = std::max(worst, r.max_drift_ratio);
  }
  CHECK(worst < 0.6);  // measured 0.33 (paper), 0.44 (truck); 15 s runs reach 0.39
}

TEST_CASE("the node's tick allocates nothing with the monitors on") {
  Loop l(monitored(2), noisy_plant(2, PlantPreset::Truck, 9));
  for (int i = 0; i < 100; ++i) l.step(5e-3);
  const long before = alloc_counter::count();
  for (int i = 0; i < 5000; ++i) l.step(i % 1000 < 500 ? 5e-3 : 15e-3);
  l.start(Inject::Constant);
  for (int i = 0; i < 200; ++i) l.step(i < 100 ? 15e-3 : 5e-3);  // the step moves air: detected
  CHECK(alloc_counter::count() == before);
  CHECK(l.ctrl.safe());  // the monitors were running: the forged reading tripped them
}

TEST_CASE("the monitors are configured through their fields and validated") {
  ControllerNodeConfig c = monitored(1);
  CHECK(c.validate().empty());
  c.rationality.window_ticks = 100;
  CHECK(c.validate().find("rationality.window_ticks") != std::string::npos);
  c = monitored(1);
  c.rationality.p_band = -1;
  CHECK(c.validate().find("rationality.p_band") != std::string::npos);
}

TEST_CASE("the x3 observer integrates the nominal flow of the command that acted: +Umax supplying below PS, -Umax exhausting above P0, 0 closed") {
  // Readings made by the nominal model itself (the command sent at one tick acts until the next
  // sample): the observer predicts each one exactly, so its innovation stays at rounding. A
  // sign or a condition wrong in the nominal flow leaves a steady innovation of about
  // q Umax / gain per wrong Umax (28 J for a wrong sign on valveset 1) that its 40 J threshold alone would never show.
  const ControllerParams cp = clutchctl::valveset_controller(1);
  const ActuatorModel& m = cp.model;
  const double q = m.R * m.T0 * cp.period * clutchctl::rated_umax(m);  // [J] per open tick
  const double x1 = 5e-3, V = m.V(x1);
  struct Phase { bool s, e; int ticks; double p0; };  // p0 > 0: the chamber starts there
  const Phase phases[] = {{true, false, 120, 2e5}, {false, false, 60, 0}, {false, true, 120, 0},
                          {true, false, 40, m.PS}, {false, true, 40, m.P0}};
  for (const Phase& ph : phases) {
    clutchctl::node::Rationality r(clutchctl::node::RationalityParams{}, cp);
    double x3 = (ph.p0 > 0 ? ph.p0 : 3e5) * V;
    bool acted_s = false, acted_e = false;
    for (int k = 0; k < ph.ticks; ++k) {
      const double p = x3 / V;
      if (acted_s && p < m.PS) x3 += q;
      if (acted_e && p > m.P0) x3 -= q;
      r.tick(true, x1, x3 / V);
      r.on_command(ph.s, ph.e);
      acted_s = ph.s;
      acted_e = ph.e;
    }
    std::printf("  observer, supply %d exhaust %d from %.2f bar: largest innovation %.2e J (q Umax %.3f J)\n",
                int(ph.s), int(ph.e), (ph.p0 > 0 ? ph.p0 : 3e5) * 1e-5, r.max_innovation(), q);
    CHECK(r.max_innovation() < 1e-6 * q);
  }
}

TEST_MAIN()
