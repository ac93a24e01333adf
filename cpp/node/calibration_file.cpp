#include "node/calibration_file.hpp"

#include <cmath>
#include <set>
#include <type_traits>

#include "controller/controller.hpp"
#include "node/config.hpp"
#include "node/toml_doc.hpp"

namespace clutchctl::node {

namespace {

using toml_doc::Value;
using Kind = Value::Kind;

[[noreturn]] void fail(const std::string& path, const std::string& key, const Value& v, const std::string& what) {
  throw ConfigError(path + ":" + std::to_string(v.line) + ": " + key + ": " + what);
}

template <class V> void read_value(const std::string& path, const std::string& key, const Value& v, V& out) {
  if constexpr (std::is_same_v<V, bool>) {
    if (v.kind != Kind::Bool) fail(path, key, v, "expected true or false, got " + v.text);
    out = v.b;
  } else if constexpr (std::is_enum_v<V> || std::is_integral_v<V>) {
    if (v.kind != Kind::Integer) fail(path, key, v, "expected a whole number, got " + v.text);
    out = static_cast<V>(v.i);
  } else {
    if (v.kind != Kind::Float && v.kind != Kind::Integer) fail(path, key, v, "expected a number, got " + v.text);
    out = static_cast<V>(v.f);
  }
}

// Every field of S under "<table>.<name>" (nested structs as sub-tables), from the registry.
template <class S>
void apply_table(const std::string& path, const toml_doc::Document& doc, const std::string& table, S& obj,
                 std::set<std::string>& used) {
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    const std::string key = table + "." + f.name;
    if constexpr (std::is_class_v<V>) {
      apply_table(path, doc, key, obj.*mp, used);
    } else {
      const auto it = doc.find(key);
      if (it == doc.end()) return;
      read_value(path, key, it->second, obj.*mp);
      used.insert(key);
    }
  });
}

}  // namespace

CalibratedPlant load_calibrated_plant(const std::string& path) {
  toml_doc::Document doc;
  try {
    doc = toml_doc::parse_file(path);
  } catch (const toml_doc::ParseError& e) {
    throw ConfigError(e.what());
  }
  const auto vs = doc.find("calibration.valveset");
  if (vs == doc.end())
    throw ConfigError(path + ": not a clutchctl calibration (no calibration.valveset; write one with "
                             "`clutchctl calibrate`)");
  if (vs->second.kind != Kind::Integer || (vs->second.i != 1 && vs->second.i != 2))
    fail(path, "calibration.valveset", vs->second, "must be 1 or 2, got " + vs->second.text);
  CalibratedPlant out;
  out.valveset = int(vs->second.i);
  PlantPreset preset = PlantPreset::Truck;
  const auto base = doc.find("calibration.base");
  if (base != doc.end()) {
    const std::string& b = base->second.text;
    if (base->second.kind != Kind::String || (b != "paper" && b != "realistic" && b != "truck"))
      fail(path, "calibration.base", base->second, "must be \"paper\", \"realistic\" or \"truck\", got " + b);
    preset = b == "paper" ? PlantPreset::Paper : b == "realistic" ? PlantPreset::Realistic : PlantPreset::Truck;
  }
  out.plant = valveset_plant(out.valveset, preset);
  std::set<std::string> used;
  apply_table(path, doc, "plant", out.plant, used);
  for (const auto& [key, v] : doc)
    if (key.compare(0, 6, "plant.") == 0 && !used.count(key)) fail(path, key, v, "not a PlantParams field");
  const std::string e = out.plant.validate();
  if (!e.empty()) throw ConfigError(path + ": plant." + e);
  return out;
}

void apply_belief(ControllerParams& c, const PlantParams& plant) {
  c.model = plant.model;
  ValveBelief& v = c.robust.valves;
  v.orifice = plant.flow == FlowModel::Orifice;
  v.umax_supply = plant.umax_supply;
  v.umax_exhaust = plant.umax_exhaust;
  v.kappa = plant.kappa;
  v.dead_time = plant.dead_time;
  v.supply_open_delay = plant.supply_open_delay;
  v.supply_close_delay = plant.supply_close_delay;
  v.exhaust_open_delay = plant.exhaust_open_delay;
  v.exhaust_close_delay = plant.exhaust_close_delay;
  // IV's friction estimate starts at the calibrated Fc (not at 0, as with no knowledge).
  c.robust.friction_init = plant.friction.enabled ? plant.friction.Fc : 0.0;
}

}  // namespace clutchctl::node
