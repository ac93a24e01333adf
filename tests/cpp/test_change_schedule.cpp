// A plant that changes while it runs (plant/change_schedule.hpp, Plant::set_changes): the
// schedule's interpolation and validation, the identity schedule bit-identical to none, each
// change reaching the physics it names, bit-reproducible closed-loop runs, and no allocation in
// the loop with a schedule.
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "benchmark_sequence.hpp"
#include "check.hpp"
#include "plant/truck.hpp"
#include "sim/closed_loop.hpp"

#include "alloc_counter.hpp"

using namespace clutchctl;

namespace {
constexpr ValveCommand kClosed{false, false}, kSupply{true, false}, kExhaust{false, true};
constexpr double kInf = std::numeric_limits<double>::infinity();

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

ChangeSchedule wear(double t_end) {
  ChangeSchedule s;
  s.add(0.0, PlantChange{});
  PlantChange end;
  end.Kl = 0.75;
  end.Ll = 1.15;
  end.supply_capacity = end.exhaust_capacity = 0.8;
  end.close_delay = 1.4;
  s.add(t_end, end);
  return s;
}

bool same_logs(const RunLog& a, const RunLog& b) {
  bool same = a.x1.size() == b.x1.size();
  for (std::size_t i = 0; same && i < a.x1.size(); ++i)
    same = same_bits(a.x1[i], b.x1[i]) && same_bits(a.p[i], b.p[i]) && a.w[i] == b.w[i] &&
           same_bits(a.air_in[i], b.air_in[i]);
  return same;
}

// Runs the plant from rest at 0 with the supply held open for n periods; the air supplied.
double supply_air(const PlantParams& pp, const ChangeSchedule* s, int n) {
  Plant p(pp);
  if (s) p.set_changes(*s);
  for (int k = 0; k < n; ++k) p.step(kSupply);
  return p.air_in();
}
}  // namespace

TEST_CASE("the schedule is linear between knots and held outside them") {
  ChangeSchedule s;
  PlantChange a, b;
  a.Kl = 1.0;
  b.Kl = 0.5;
  b.supply_max = 7e5;
  s.add(10.0, a);
  s.add(20.0, b);
  std::size_t cur = 0;
  CHECK(s.at(0.0, cur).Kl == 1.0);   // before the first knot: the first
  CHECK(s.at(15.0, cur).Kl == 0.75);
  CHECK(s.at(15.0, cur).supply_max == kInf);  // inf at one end: the earlier knot's value
  CHECK(s.at(25.0, cur).Kl == 0.5);  // after the last: the last
  CHECK(s.at(25.0, cur).supply_max == 7e5);
  CHECK(s.at(12.0, cur).Kl == 0.9);  // back in time: the cursor starts again
  ChangeSchedule sag;
  for (auto [t, p] : {std::pair{0.0, 9.5e5}, {20.0, 9.5e5}, {50.0, 7e5}, {70.0, 7e5}, {100.0, 9.5e5}}) {
    PlantChange c;
    c.supply_max = p;
    sag.add(t, c);
  }
  cur = 0;
  CHECK_CLOSE(sag.at(35.0, cur).supply_max, 8.25e5, 1e-12, 0.0);
  CHECK(sag.at(60.0, cur).supply_max == 7e5);
  CHECK_CLOSE(sag.at(85.0, cur).supply_max, 8.25e5, 1e-12, 0.0);
  CHECK(sag.at(500.0, cur).supply_max == 9.5e5);
  CHECK(ChangeSchedule{}.at(3.0, cur).Kl == 1.0);
}

TEST_CASE("a bad schedule is refused at configure time") {
  Plant plant(valveset_plant(1, PlantPreset::Realistic));
  auto refused = [&](const ChangeSchedule& s) {
    try {
      plant.set_changes(s);
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  ChangeSchedule order;
  order.add(2.0, PlantChange{});
  order.add(1.0, PlantChange{});
  CHECK(refused(order));
  ChangeSchedule zero;
  PlantChange c;
  c.Kl = 0.0;
  zero.add(0.0, c);
  CHECK(refused(zero));
  ChangeSchedule low;
  PlantChange l;
  l.supply_max = 0.5e5;  // below ambient
  low.add(0.0, l);
  CHECK(refused(low));
  // Closing delays of 5 ms made 6 times longer: 30 ms with the dead time, beyond the valve
  // event queue's 28 periods; 5 times (25 ms) fits.
  PlantParams five = valveset_plant(1, PlantPreset::Realistic);
  five.supply_close_delay = five.exhaust_close_delay = 5e-3;
  Plant plant5(five);
  auto refused5 = [&](double factor) {
    ChangeSchedule s;
    PlantChange d;
    d.close_delay = factor;
    s.add(0.0, d);
    try {
      plant5.set_changes(s);
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  CHECK(refused5(6.0));
  CHECK(!refused5(5.0));
  ChangeSchedule full;
  for (std::size_t i = 0; i < ChangeSchedule::kMaxKnots; ++i) CHECK(full.add(double(i), PlantChange{}));
  CHECK(!full.add(99.0, PlantChange{}));
  CHECK(!refused(full));
}

TEST_CASE("the identity schedule is bit-identical to none, on every plant") {
  const std::vector<double> ref = bench::reference(1);
  for (PlantPreset preset : {PlantPreset::Paper, PlantPreset::Realistic, PlantPreset::Truck})
    for (ControllerType type : {ControllerType::Global, ControllerType::Robust}) {
      PlantParams pp = valveset_plant(2, preset);
      pp.x1_noise = 5e-6;
      pp.p_noise = 200.0;
      const ControllerParams cp = valveset_controller(2, type);
      RunOptions id;
      id.changes.add(0.0, PlantChange{});
      id.changes.add(3.0, PlantChange{});
      const RunLog a = run_closed_loop(cp, pp, ref.data(), ref.size());
      const RunLog b = run_closed_loop(cp, pp, ref.data(), ref.size(), id);
      CHECK(same_logs(a, b));
    }
}

TEST_CASE("each change reaches the physics it names") {
  // Load: at rest under the same air, a softer clutch (Kl x0.75) sits further out.
  PlantParams pp = valveset_plant(1, PlantPreset::Realistic);
  pp.x1_init = 5e-3;
  pp.p_init = pp.model.P0 + pp.model.fl(5e-3) / pp.model.A;
  ChangeSchedule soft;
  PlantChange c;
  c.Kl = 0.75;
  soft.add(0.0, c);
  Plant a(pp), b(pp);
  b.set_changes(soft);
  for (int k = 0; k < 500; ++k) {
    a.step(kClosed);
    b.step(kClosed);
  }
  CHECK_CLOSE(a.state()(0), 5e-3, 0.0, 1e-6);
  CHECK(b.state()(0) > a.state()(0) + 1e-3);
  CHECK(b.change().Kl == 0.75 && a.change().Kl == 1.0);
  // Capacity: 20 ms of supply from rest passes 0.8 of the air (choked, orifice flow).
  PlantParams rest = valveset_plant(1, PlantPreset::Realistic);
  ChangeSchedule cap;
  PlantChange k;
  k.supply_capacity = 0.8;
  cap.add(0.0, k);
  const double full = supply_air(rest, nullptr, 20), less = supply_air(rest, &cap, 20);
  CHECK(less < 0.85 * full && less > 0.7 * full);
  // Closing delay: the valve stays open 40 % longer after the close command.
  ChangeSchedule slow;
  PlantChange d;
  d.close_delay = 1.4;
  slow.add(0.0, d);
  auto open_after_close = [&](const ChangeSchedule* s) {
    Plant p(rest);
    if (s) p.set_changes(*s);
    for (int i = 0; i < 10; ++i) p.step(kSupply);
    int n = 0;
    for (int i = 0; i < 20; ++i) {
      p.step(kClosed);
      n += p.supply_open();
    }
    return n;
  };
  // Table II's 2.5 ms closing and 0.17 ms dead time: open 2 more periods; 3.5 ms: 3.
  CHECK(open_after_close(&slow) == open_after_close(nullptr) + 1);
  // Supply ceiling: the realistic plant's supply line at 7 bar fills less, and the truck's
  // supply pressure reads the ceiling below the tank's.
  ChangeSchedule sag;
  PlantChange s7;
  s7.supply_max = 7e5;
  sag.add(0.0, s7);
  CHECK(supply_air(rest, &sag, 60) < supply_air(rest, nullptr, 60));
  Plant truck(valveset_plant(1, PlantPreset::Truck));
  CHECK(truck.supply_pressure() == 9.5e5);
  truck.set_changes(sag);
  CHECK(truck.supply_pressure() == 7e5);
  truck.reset();  // the schedule stays, from t = 0 again
  CHECK(truck.supply_pressure() == 7e5);
  truck.set_changes(ChangeSchedule{});
  CHECK(truck.supply_pressure() == 9.5e5);
}

TEST_CASE("a changing run is bit-reproducible, also in chunks, and allocates nothing in the loop") {
  const std::vector<double> ref = bench::reference(2);
  PlantParams pp = valveset_plant(2, PlantPreset::Truck);
  pp.x1_noise = 5e-6;
  pp.p_noise = 200.0;
  const ControllerParams cp = valveset_controller(2, ControllerType::Robust);
  RunOptions opt;
  opt.changes = wear(double(ref.size()) * 1e-3);
  const RunLog a = run_closed_loop(cp, pp, ref.data(), ref.size(), opt);
  const RunLog b = run_closed_loop(cp, pp, ref.data(), ref.size(), opt);
  CHECK(same_logs(a, b));
  const RunLog none = run_closed_loop(cp, pp, ref.data(), ref.size());
  CHECK(!same_logs(a, none));
  ClosedLoop loop(cp, pp, opt);
  RunLog first = loop.run(ref.data(), 4000), second = loop.run(ref.data() + 4000, ref.size() - 4000);
  bool same = true;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const double x = i < 4000 ? first.x1[i] : second.x1[i - 4000];
    same = same && same_bits(x, a.x1[i]);
  }
  CHECK(same);
  // The periods themselves: a plant with a schedule stepped by hand, no allocation.
  Plant plant(pp);
  Controller c(cp);
  plant.set_changes(opt.changes);
  Measurement y;
  const long before = alloc_counter::count();
  for (double r : ref) plant.step(loop_period(c, plant, r, false, y).cmd);
  CHECK(alloc_counter::count() - before == 0);
  CHECK(plant.change().Kl < 1.0 && plant.change().Kl > 0.75);
}

TEST_MAIN()

TEST_CASE("a load change is the plant with that load: Kl, Ml and Ll each scaled, bit for bit") {
  // PlantChange's load factors scale the model's load characteristic fl(x1) = Kl (1 - exp(-Ll x1))
  // + Ml x1 (Table III); each is checked alone, on a run that moves through the load curve.
  for (int which = 0; which < 3; ++which) {
    PlantParams scaled = valveset_plant(1, PlantPreset::Realistic);
    PlantChange c;
    double& f = which == 0 ? c.Kl : which == 1 ? c.Ml : c.Ll;
    f = 0.8;
    (which == 0 ? scaled.model.Kl : which == 1 ? scaled.model.Ml : scaled.model.Ll) *= 0.8;
    ChangeSchedule s;
    s.add(0.0, c);
    Plant a(scaled), b(valveset_plant(1, PlantPreset::Realistic));
    b.set_changes(s);
    bool same = true;
    for (int k = 0; k < 600; ++k) {
      const ValveCommand cmd = k < 40 ? kSupply : k < 300 ? kClosed : k < 320 ? kExhaust : kClosed;
      a.step(cmd);
      b.step(cmd);
      for (int i = 0; i < 3; ++i) same = same && same_bits(a.state()(i), b.state()(i));
    }
    CHECK(same);
    CHECK(a.state()(0) > 1e-3);  // it moved through the load curve
  }
}

TEST_CASE("a close made earlier by a falling closing delay supersedes the slow close still pending") {
  // Table II's valve timing (0.17 ms dead time, 0.5 ms opening, 2.5 ms closing), its closing
  // delay x10 (25 ms) up to 11.5 ms and x1 from 12 ms. The supply opens at tick 10 (open at
  // 10.67 ms), is closed at tick 11 under the slow delay (due at 36.17 ms), opened at tick 12
  // (due at 12.67 ms: it supersedes that close, and the valve is open already) and closed at
  // tick 13 under the fast delay (due at 15.67 ms). Each command takes effect at its own time:
  // the valve is open from 10.67 to 15.67 ms, and the slow close still pending from tick 11
  // neither holds it open nor opens it again.
  PlantParams pp;
  pp.dead_time = 0.17e-3;
  pp.supply_open_delay = 0.5e-3;
  pp.supply_close_delay = 2.5e-3;
  ChangeSchedule s;
  PlantChange slow, fast;
  slow.close_delay = 10.0;
  s.add(0.0, slow);
  s.add(11.5e-3, slow);
  s.add(12e-3, fast);
  Plant plant(pp);
  plant.set_changes(s);
  std::vector<int> open;
  for (int k = 0; k < 40; ++k) {
    plant.step(k == 10 || k == 12 ? kSupply : kClosed);
    open.push_back(plant.supply_open());  // at the end of period k, t = (k + 1) ms
  }
  for (int k = 0; k < 40; ++k) CHECK(open[k] == (k >= 10 && k <= 14));
  CHECK_CLOSE(plant.air_in(), pp.umax_supply * (15.67e-3 - 10.67e-3), 1e-9, 0.0);
}
