// A clutch that changes while it runs (issue 21, part 3): a schedule of plant changes, applied by
// the plant itself between periods. Wear, dirt and temperature move the load, the valves'
// capacities and their closing times over minutes; a supply that sags caps the supply line. The
// controller is told nothing. Fixed capacity, so a Plant stays copyable without allocation and
// the run stays in C++ and bit-reproducible.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>

namespace clutchctl {

// The plant's parameters at one time, relative to its own (PlantParams): factors on the load's
// Kl, Ml, Ll, on both valves' rated flows and on both closing delays, and a ceiling on the supply
// pressure [Pa abs] (infinite: none; below the tank's or model.PS, it is the supply). The
// identity (every default) leaves the plant's arithmetic bit-identical to no schedule at all.
struct PlantChange {
  double Kl = 1.0, Ml = 1.0, Ll = 1.0;
  double supply_capacity = 1.0, exhaust_capacity = 1.0;
  double close_delay = 1.0;
  double supply_max = std::numeric_limits<double>::infinity();
};

// One knot of the schedule: the change in force at time t [s] of the run (the plant's time, 0 at
// reset).
struct ChangeKnot {
  double t = 0.0;
  PlantChange c;
};

// Knots in increasing time; between two knots every field is linear in time (a supply_max that
// is infinite at either end holds the earlier knot's value up to the later knot); before the
// first knot the first holds, after the last the last. Empty: no change.
struct ChangeSchedule {
  static constexpr std::size_t kMaxKnots = 16;
  std::array<ChangeKnot, kMaxKnots> knots{};
  std::size_t n = 0;

  // Appends a knot; false when full (the caller's validate() reports it).
  bool add(double t, const PlantChange& c) noexcept {
    if (n == kMaxKnots) return false;
    knots[n++] = ChangeKnot{t, c};
    return true;
  }

  // Empty when valid, else one line naming the knot. P0: ambient [Pa].
  std::string validate(double P0) const {
    auto bad = [](std::size_t i, const char* what) {
      return "change schedule: knot " + std::to_string(i) + ": " + what;
    };
    for (std::size_t i = 0; i < n; ++i) {
      const ChangeKnot& k = knots[i];
      if (!(std::isfinite(k.t) && k.t >= 0.0)) return bad(i, "t must be a finite time >= 0 s");
      if (i > 0 && !(k.t > knots[i - 1].t)) return bad(i, "times must increase");
      for (double f : {k.c.Kl, k.c.Ml, k.c.Ll, k.c.supply_capacity, k.c.exhaust_capacity, k.c.close_delay})
        if (!(f > 0.0 && f <= 10.0)) return bad(i, "every factor must be in (0, 10]");
      if (!(k.c.supply_max > P0)) return bad(i, "supply_max must be above model.P0 (or inf: none)");
    }
    return {};
  }

  // The change at time t [s]. cursor: the knot index of the last call (times only move forward
  // in a run; a smaller t starts again from 0). Real-time safe.
  PlantChange at(double t, std::size_t& cursor) const noexcept {
    if (n == 0) return PlantChange{};
    if (cursor >= n || knots[cursor].t > t) cursor = 0;
    while (cursor + 1 < n && knots[cursor + 1].t <= t) ++cursor;
    const ChangeKnot& a = knots[cursor];
    if (cursor + 1 == n || t <= a.t) return a.c;
    const ChangeKnot& b = knots[cursor + 1];
    const double s = (t - a.t) / (b.t - a.t);
    auto lerp = [s](double x, double y) { return x + s * (y - x); };
    PlantChange c;
    c.Kl = lerp(a.c.Kl, b.c.Kl);
    c.Ml = lerp(a.c.Ml, b.c.Ml);
    c.Ll = lerp(a.c.Ll, b.c.Ll);
    c.supply_capacity = lerp(a.c.supply_capacity, b.c.supply_capacity);
    c.exhaust_capacity = lerp(a.c.exhaust_capacity, b.c.exhaust_capacity);
    c.close_delay = lerp(a.c.close_delay, b.c.close_delay);
    c.supply_max = std::isinf(a.c.supply_max) || std::isinf(b.c.supply_max) ? a.c.supply_max
                                                                              : lerp(a.c.supply_max, b.c.supply_max);
    return c;
  }
};

}  // namespace clutchctl
