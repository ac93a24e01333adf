// The parameter visitors (for_each_field): every field once, and validate() refusing each
// value beyond a field's limits with the field's name.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "check.hpp"
#include "controller/controller.hpp"
#include "plant/plant.hpp"
#include "node/rationality.hpp"
#include "plant/truck.hpp"

using namespace clutchctl;

namespace {

struct Slot {
  std::size_t offset, size, align;
};

// Visits T and checks: names unique, members distinct, and the members tile the struct (a gap
// as large as the next member's alignment would be a member the visitor forgot).
template <class T> int check_tiles(const char* what) {
  const T obj{};
  const char* base = reinterpret_cast<const char*>(&obj);
  std::vector<Slot> slots;
  std::set<std::string> names;
  int visits = 0;
  T::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    ++visits;
    if (!names.insert(f.name).second) check::fail(__FILE__, __LINE__, std::string(what) + ": " + f.name + " twice");
    const std::size_t off = std::size_t(reinterpret_cast<const char*>(&(obj.*mp)) - base);
    slots.push_back({off, sizeof(V), alignof(V)});
  });
  std::sort(slots.begin(), slots.end(), [](const Slot& a, const Slot& b) { return a.offset < b.offset; });
  std::size_t end = 0;
  for (const Slot& s : slots) {
    if (s.offset < end) check::fail(__FILE__, __LINE__, std::string(what) + ": overlapping members");
    if (s.offset - end >= s.align) check::fail(__FILE__, __LINE__, std::string(what) + ": a member is not visited");
    end = s.offset + s.size;
  }
  if (sizeof(T) - end >= alignof(T)) check::fail(__FILE__, __LINE__, std::string(what) + ": a trailing member is not visited");
  return visits;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

// Values just beyond each limit of f (and NaN unless allowed), as doubles.
std::vector<double> beyond(const FieldInfo& f) {
  std::vector<double> v;
  if (!f.nan_ok()) v.push_back(std::nan(""));
  if (std::isfinite(f.min)) v.push_back(f.min_open() ? f.min : f.min - std::max(1.0, std::fabs(f.min)));
  if (std::isfinite(f.max)) v.push_back(f.max_open() ? f.max : f.max + std::max(1.0, std::fabs(f.max)));
  v.push_back(INFINITY);
  return v;
}

// Sets every limited field of the struct reached by get(root) beyond its limits in turn and
// checks that root.validate() names "<prefix><field>". Returns the number of refusals checked.
// Of the structs the parent checks only while in use (the truck options, the parameters of one
// controller type) only those named in `in_use`.
template <class Root, class S, class Get>
int check_refusals(const Root& preset, const std::string& prefix, Get get, const std::set<std::string>& in_use) {
  int n = 0;
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    const std::string name = prefix + f.name;
    if constexpr (std::is_class_v<V>) {
      if (in_use.count(name) || !(f.flags & FieldInfo::kCheckedByParent))
        n += check_refusals<Root, V>(preset, name + ".", [get, mp](Root& r) -> V& { return get(r).*mp; }, in_use);
    } else if constexpr (std::is_floating_point_v<V>) {
      for (double x : beyond(f)) {
        Root r = preset;
        get(r).*mp = x;
        const std::string e = r.validate();
        if (!starts_with(e, name + " must be "))
          check::fail(__FILE__, __LINE__, name + " = " + check::fmt(x) + " gave \"" + e + "\"");
        ++n;
      }
    } else if constexpr (!std::is_same_v<V, bool>) {  // ints and enums: just outside the range
      if (std::isfinite(f.min)) {
        Root r = preset;
        get(r).*mp = static_cast<V>(static_cast<long long>(f.min) - 1);
        if (!starts_with(r.validate(), name + " must be ")) check::fail(__FILE__, __LINE__, name + " below its range");
        ++n;
      }
      if (std::isfinite(f.max)) {
        Root r = preset;
        get(r).*mp = static_cast<V>(static_cast<long long>(f.max) + 1);
        if (!starts_with(r.validate(), name + " must be ")) check::fail(__FILE__, __LINE__, name + " above its range");
        ++n;
      }
    }
  });
  return n;
}

template <class Root> int check_refusals(const Root& preset, const std::set<std::string>& in_use = {}) {
  return check_refusals<Root, Root>(preset, "", [](Root& r) -> Root& { return r; }, in_use);
}

}  // namespace

TEST_CASE("every field of every parameter struct is visited exactly once") {
  CHECK(check_tiles<ActuatorModel>("ActuatorModel") == 12);
  CHECK(check_tiles<Gains>("Gains") == 7);
  CHECK(check_tiles<ValveTimingParams>("ValveTimingParams") == 5);
  CHECK(check_tiles<ControllerParams>("ControllerParams") == 17);
  CHECK(check_tiles<PidParams>("PidParams") == 7);
  CHECK(check_tiles<SmcParams>("SmcParams") == 4);
  CHECK(check_tiles<RobustParams>("RobustParams") == 42);
  CHECK(check_tiles<ValveBelief>("ValveBelief") == 9);
  CHECK(check_tiles<PlantParams>("PlantParams") == 22);
  CHECK(check_tiles<FrictionParams>("FrictionParams") == 6);
  CHECK(check_tiles<SupplyTankParams>("SupplyTankParams") == 6);
}

TEST_CASE("the presets are within every limit") {
  for (int vs : {1, 2}) {
    CHECK(valveset_controller(vs).validate().empty());
    CHECK(valveset_plant(vs, false).validate().empty());
    CHECK(valveset_plant(vs, true).validate().empty());
    CHECK(valveset_plant(vs, PlantPreset::Truck).validate().empty());
    for (ControllerType t : {ControllerType::Robust, ControllerType::Pid, ControllerType::Smc})
      CHECK(valveset_controller(vs, t).validate().empty());
  }
}

TEST_CASE("validate() refuses NaN, infinity and values beyond each limit, naming the field") {
  // NaN, below the minimum, infinity; above the maximum of P0, PS and x1_max.
  CHECK(check_refusals(ActuatorModel{}) == 12 * 4);  // every field has a physical minimum and maximum
  CHECK(check_refusals(valveset_controller(1)) > 40);
  CHECK(check_refusals(valveset_controller(2)) > 40);
  CHECK(check_refusals(valveset_plant(1, true)) > 50);
  // The truck options are checked while enabled (the truck preset enables both).
  CHECK(check_refusals(valveset_plant(1, PlantPreset::Truck), {"friction", "supply_tank"}) > 80);
  // Controller IV's and the baselines' parameters are checked when theirs is the controller.
  CHECK(check_refusals(valveset_controller(2, ControllerType::Robust), {"robust"}) > 100);
  CHECK(check_refusals(valveset_controller(1, ControllerType::Pid), {"pid"}) > 60);
  CHECK(check_refusals(valveset_controller(1, ControllerType::Smc), {"smc"}) > 60);
  // The wording of each kind of limit.
  ControllerParams c;
  c.gains.k = 0;
  CHECK(c.validate() == "gains.k must be in (0, 1e+06] 1/s (got 0.000000)");
  c = ControllerParams{};
  c.timing.min_on = 20;
  CHECK(c.validate() == "timing.min_on must be in [0, 10] s (got 20.000000)");
  c = ControllerParams{};
  c.model.D = -1;
  CHECK(c.validate() == "model.D must be in [0, 1e+06] N s/m (got -1.000000)");
  PlantParams p;
  p.kappa = 2;
  CHECK(p.validate() == "kappa must be in (1, 2) (got 2.000000)");
  p = PlantParams{};
  p.substeps = 0;
  CHECK(p.validate() == "substeps must be in [1, 10000] (got 0)");
  c = ControllerParams{};
  c.x1_meas_max = 1e308;  // no limit at all before it had a maximum
  CHECK(c.validate() == "x1_meas_max must be in [-0.1, 0.1] m (got 1e+308)");
  p = PlantParams{};
  p.x1_init = 0.03;  // within its own limit, beyond the model's stroke: the cross-field check
  CHECK(p.validate() == "x1_init must be in [0, model.x1_max] (got 0.030000)");
}

// Every floating-point field of S with a finite minimum and maximum (a physical range, or for a
// gain a finite one): "" or the first field without.
template <class S> std::string unbounded(const std::set<std::string>& cross_field = {}) {
  std::string out;
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if constexpr (std::is_floating_point_v<V>)
      if (out.empty() && !cross_field.count(f.name) && !(std::isfinite(f.min) && std::isfinite(f.max))) out = f.name;
  });
  return out;
}

TEST_CASE("physical limits: every field has a minimum and a maximum; the values of issue 22 are refused") {
  CHECK(unbounded<ActuatorModel>().empty());
  CHECK(unbounded<PlantParams>({"x1_init"}).empty());  // x1_init: in [0, model.x1_max]
  CHECK(unbounded<FrictionParams>().empty());
  CHECK(unbounded<SupplyTankParams>().empty());
  CHECK(unbounded<ValveBelief>().empty());
  CHECK(unbounded<ControllerParams>().empty());
  CHECK(unbounded<Gains>().empty());
  CHECK(unbounded<ValveTimingParams>().empty());
  CHECK(unbounded<PidParams>().empty());
  CHECK(unbounded<SmcParams>().empty());
  CHECK(unbounded<RobustParams>().empty());
  CHECK(unbounded<node::RationalityParams>().empty());
  // Accepted before: a 10 mm mean error, or a run of NaN.
  ControllerParams c = valveset_controller(1);
  c.dead_band = 1e308;
  CHECK(c.validate() == "dead_band must be in [0, 0.005] m (got 1e+308)");
  c = valveset_controller(1);
  c.model.Kl = 1e308;
  CHECK(c.validate() == "model.Kl must be in [0, 100000] N (got 1e+308)");
  PlantParams p = valveset_plant(1);
  p.model.A = 5e-324;
  CHECK(p.validate() == "model.A must be in [0.0001, 0.1] m^2 (got 4.94066e-324)");
  p = valveset_plant(1);
  p.umax_supply = 1e308;
  CHECK(p.validate() == "umax_supply must be in [1e-06, 1] kg/s (got 1e+308)");
}

TEST_CASE("the limits in words") {
  using namespace field;
  CHECK(rule_text(positive("a", "m", "")) == "positive and finite");
  CHECK(rule_text(nonneg("a", "m", "")) == "non-negative and finite");
  CHECK(rule_text(finite("a", "m", "")) == "finite");
  CHECK(rule_text(range("a", "s", 1e-6, kNoLimit, "")) == "at least 1e-06 s");
  CHECK(rule_text(range("a", "s", -kNoLimit, 2.0, "", FieldInfo::kMaxOpen)) == "below 2 s");
  CHECK(rule_text(range("a", "", 1.0, 2.0, "", FieldInfo::kMinOpen)) == "in (1, 2]");
  CHECK(rule_text(range("a", "", 1.0, 2.0, "", 0, "one or two")) == "one or two");
  CHECK(rule_text_for<bool>(plain("a", "")).empty());
}

TEST_MAIN()
