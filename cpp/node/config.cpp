#include "node/config.hpp"

#include <cmath>
#include <cstdio>
#include <functional>
#include <set>
#include <type_traits>

#include "node/calibration_file.hpp"
#include "node/toml_doc.hpp"

namespace clutchctl::node {

namespace {

using toml_doc::Value;
using Kind = Value::Kind;

struct Ctx {
  const std::string& file;
  std::string where(const std::string& key, const Value& v) const {
    return file + ":" + std::to_string(v.line) + ": " + key;
  }
  [[noreturn]] void fail(const std::string& key, const Value& v, const std::string& what) const {
    throw ConfigError(where(key, v) + ": " + what);
  }
  double number(const std::string& key, const Value& v) const {
    if (v.kind != Kind::Float && v.kind != Kind::Integer) fail(key, v, "expected a number, got " + v.text);
    if (!std::isfinite(v.f)) fail(key, v, "must be finite");
    return v.f;
  }
  long long integer(const std::string& key, const Value& v, long long lo, long long hi) const {
    if (v.kind != Kind::Integer) fail(key, v, "expected a whole number, got " + v.text);
    if (v.i < lo || v.i > hi)
      fail(key, v, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + v.text);
    return v.i;
  }
  bool boolean(const std::string& key, const Value& v) const {
    if (v.kind != Kind::Bool) fail(key, v, "expected true or false, got " + v.text);
    return v.b;
  }
  std::string string(const std::string& key, const Value& v) const {
    if (v.kind != Kind::String) fail(key, v, "expected a \"string\", got " + v.text);
    return v.text;
  }
  static std::string toml_num(double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", x);
    return b;
  }
};

using Setter = std::function<void(DaemonConfig&, const Ctx&, const std::string&, const Value&)>;
struct Key {
  std::string name;
  Setter set;
};

Setter can_id(std::uint32_t CanIds::*field) {
  return [field](DaemonConfig& c, const Ctx& x, const std::string& k, const Value& v) {
    c.node.ids.*field = static_cast<std::uint32_t>(x.integer(k, v, 0, 0x7FF));
  };
}

ControllerType parse_type(const Ctx& x, const std::string& k, const Value& v) {
  const std::string s = x.string(k, v);
  ControllerType t{};
  if (parse_controller_type(s.c_str(), t)) return t;  // the names: controller/controller.hpp
  x.fail(k, v, "must be " + controller_type_choices() + ", got \"" + s + "\"");
}

// A parameter field's value from the file, by the field's type.
void read(const Ctx& x, const std::string& k, const Value& v, double& out) { out = x.number(k, v); }
void read(const Ctx& x, const std::string& k, const Value& v, bool& out) { out = x.boolean(k, v); }
// The field's own limits are checked by validate(), naming the key.
void read(const Ctx& x, const std::string& k, const Value& v, int& out) {
  out = static_cast<int>(x.integer(k, v, -1000000000, 1000000000));
}
void read(const Ctx& x, const std::string& k, const Value& v, ControllerType& out) {
  out = parse_type(x, k, v);
}
void read(const Ctx& x, const std::string& k, const Value& v, can::E2EProfile& out) {
  const std::string s = x.string(k, v);
  if (s == "clutchctl") out = can::E2EProfile::Clutchctl;
  else if (s == "autosar_p1") out = can::E2EProfile::AutosarP1;
  else x.fail(k, v, "must be \"clutchctl\" or \"autosar_p1\", got \"" + s + "\"");
}

// A node key of its own (field::keyed), checked against the field's limits in the key's unit,
// with the wording the keys always had ("must be in 1..14, got 15", "must be in 1..10000 ms").
template <class V>
void read_key(const FieldInfo& f, const Ctx& x, const std::string& k, const Value& v, V& out) {
  if constexpr (std::is_enum_v<V>) {
    const std::string s = x.string(k, v);
    for (int i = int(f.min); i <= int(f.max); ++i)
      if (s == to_string(static_cast<V>(i))) {
        out = static_cast<V>(i);
        return;
      }
    x.fail(k, v, std::string("must be ") + (f.rule ? f.rule : rule_text(f).c_str()) + ", got \"" + s + "\"");
  } else if constexpr (std::is_integral_v<V>) {
    out = static_cast<V>(x.integer(k, v, static_cast<long long>(f.min), static_cast<long long>(f.max)));
  } else {
    const double in_key = x.number(k, v);
    if (!within(f, in_key * f.key_scale)) {
      const std::string unit = *f.key_unit ? std::string(" ") + f.key_unit : std::string();
      x.fail(k, v, "must be in " + Ctx::toml_num(f.min / f.key_scale) + ".." + Ctx::toml_num(f.max / f.key_scale) +
                       unit + ", got " + v.text);
    }
    out = in_key * f.key_scale;
  }
}

// "<table>.<field>" for every field of S (reached from the config by get), from its visitor:
// the plain fields first, then each nested struct's as the table "<table>.<field>".
template <class S, class Get>
void add_fields(std::vector<Key>& out, const std::string& table, Get get) {
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    if constexpr (!std::is_class_v<member_t<decltype(mp)>>)
      out.push_back({table + "." + f.name,
                     [get, mp](DaemonConfig& c, const Ctx& x, const std::string& k, const Value& v) {
                       read(x, k, v, get(c).*mp);
                     }});
  });
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if constexpr (std::is_class_v<V>)
      add_fields<V>(out, table + "." + f.name, [get, mp](DaemonConfig& c) -> V& { return get(c).*mp; });
  });
}

// Set in this order: the preset first, so that every override applies on top of it.
std::vector<Key> make_keys() {
  std::vector<Key> k = {
      {"controller.valveset", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.valveset = static_cast<int>(x.integer(n, v, 1, 2));
       }},
  };
  // The node's keys, each from its description (ControllerNodeConfig::for_each_field): the
  // controller.* table first, then the safety keys and tables.
  ControllerNodeConfig::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if constexpr (std::is_class_v<V>)
      add_fields<V>(k, f.key, [mp](DaemonConfig& c) -> V& { return c.node.*mp; });
    else
      k.push_back({f.key, [f, mp](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
                     read_key(f, x, n, v, c.node.*mp);
                   }});
  });
  const std::vector<Key> rest = {
      {"can.sensor_id", can_id(&CanIds::sensor)},
      {"can.valve_cmd_id", can_id(&CanIds::valve_cmd)},
      {"can.reference_id", can_id(&CanIds::reference)},
      {"can.status_id", can_id(&CanIds::status)},
      {"can.load_estimate_id", can_id(&CanIds::load_estimate)},
      {"can.supervisor_id", can_id(&CanIds::supervisor)},
      {"can.sensor_auth_id", can_id(&CanIds::sensor_auth)},
      {"can.valve_cmd_auth_id", can_id(&CanIds::valve_cmd_auth)},
      {"can.reference_auth_id", can_id(&CanIds::reference_auth)},
      {"can.error_frames", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.error_frames = x.boolean(n, v);
       }},
      {"rt.priority", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.rt.priority = static_cast<int>(x.integer(n, v, 0, 99));
       }},
      {"rt.lock_memory", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.rt.lock_memory = x.boolean(n, v);
       }},
      {"rt.cpu_dma_latency_us", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.rt.cpu_dma_latency_us = static_cast<int>(x.integer(n, v, -1, 1000000));
       }},
      {"rt.warm_us", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.rt.warm_us = static_cast<int>(x.integer(n, v, 0, 500));
       }},
      // Applied with the preset, before every other key (parse_config): here only to be known.
      {"controller.belief", [](DaemonConfig&, const Ctx&, const std::string&, const Value&) {}},
      {"robust.state_file", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.robust_state_file = x.string(n, v);
       }},
      {"secoc.key_file", [](DaemonConfig& c, const Ctx& x, const std::string& n, const Value& v) {
         c.secoc_key_file = x.string(n, v);
       }},
  };
  k.insert(k.end(), rest.begin(), rest.end());
  return k;
}

const std::vector<Key>& keys() {
  static const std::vector<Key> k = make_keys();
  return k;
}

// The table part of a key, for the "unknown key" hint.
std::string table_of(const std::string& key) {
  const std::size_t dot = key.rfind('.');
  return dot == std::string::npos ? std::string() : key.substr(0, dot);
}

}  // namespace

std::vector<std::string> config_keys() {
  std::vector<std::string> out;
  for (const Key& k : keys()) out.push_back(k.name);
  return out;
}

DaemonConfig parse_config(const std::string& text, const std::string& filename) {
  toml_doc::Document doc;
  try {
    doc = toml_doc::parse(text, filename);
  } catch (const toml_doc::ParseError& e) {
    throw ConfigError(e.what());
  }
  const Ctx x{filename};
  std::set<std::string> known;
  for (const Key& k : keys()) known.insert(k.name);
  for (const auto& [key, v] : doc) {
    if (known.count(key)) continue;
    const std::string table = table_of(key);
    std::string hint;
    for (const Key& k : keys())
      if (table_of(k.name) == table) hint += (hint.empty() ? "" : ", ") + k.name.substr(table.size() + 1);
    x.fail(key, v, hint.empty() ? "unknown key (tables: [controller], [controller.model], [controller.gains], "
                                  "[controller.timing], [controller.robust], [controller.robust.valves], "
                                  "[controller.pid], [controller.smc], [can], [safety], [status], [rt], "
                                  "[robust], [secoc])"
                                : "unknown key; [" + table + "] knows " + hint);
  }

  DaemonConfig c;
  // The preset first, then every other key over it.
  auto it = doc.find("controller.valveset");
  if (it != doc.end()) keys()[0].set(c, x, it->first, it->second);
  ControllerType type = ControllerType::Combined;
  it = doc.find("controller.type");
  if (it != doc.end()) type = parse_type(x, it->first, it->second);
  c.node.controller = valveset_controller(c.valveset, type);
  // A type request on the bus may select any type: each one's part of the preset, whichever
  // type is configured (IV: Table II's valves; the baselines: their tuned gains).
  c.node.controller.robust = valveset_controller(c.valveset, ControllerType::Robust).robust;
  c.node.controller.pid = valveset_controller(c.valveset, ControllerType::Pid).pid;
  c.node.controller.smc = valveset_controller(c.valveset, ControllerType::Smc).smc;
  // A calibration of this clutch (clutchctl calibrate): the controller's model and IV's valves
  // from it, before the other keys (which may still override single fields). A relative path is
  // relative to the configuration file.
  it = doc.find("controller.belief");
  if (it != doc.end()) {
    std::string path = x.string(it->first, it->second);
    const std::size_t slash = filename.rfind('/');
    if (!path.empty() && path[0] != '/' && slash != std::string::npos) path = filename.substr(0, slash + 1) + path;
    CalibratedPlant cal;
    try {
      cal = load_calibrated_plant(path);
    } catch (const ConfigError& e) {
      x.fail(it->first, it->second, e.what());
    }
    if (cal.valveset != c.valveset)
      x.fail(it->first, it->second, path + " is calibrated for valveset " + std::to_string(cal.valveset) +
                                        ": set controller.valveset = " + std::to_string(cal.valveset));
    apply_belief(c.node.controller, cal.plant);
  }
  for (const Key& k : keys()) {
    if (k.name == "controller.valveset" || k.name == "controller.belief") continue;
    it = doc.find(k.name);
    if (it != doc.end()) k.set(c, x, it->first, it->second);
  }

  // Cross-field checks: name the key (and its line, when the file set it).
  const std::string e = c.node.validate();
  if (!e.empty()) {
    // validate() names fields as "controller.gains.k ..." (the key itself) or as
    // "stale_hold_ticks ..." / "sensor_timeout ..." (the key's last part, maybe without "_ms").
    std::string best;
    std::size_t named = 0;  // characters of e that name it
    // The node names its nested safety parameters without the table ("e2e.sensor.window_size",
    // "rationality.x1_band" for safety.e2e.sensor.window_size, ...).
    for (const Key& k : keys()) {
      const std::string& n = k.name;
      const std::string safety = "safety.";
      const std::string m = n.compare(0, safety.size(), safety) == 0 ? n.substr(safety.size()) : n;
      for (const std::string& name : {n, m})
        if (e.compare(0, name.size(), name) == 0 && (e.size() == name.size() || e[name.size()] == ' ') &&
            name.size() > named) {
          best = n;
          named = name.size();
        }
    }
    if (best.empty()) {
      const std::string word = e.substr(0, e.find(' '));
      for (const Key& k : keys()) {
        const std::string n = k.name;
        const std::string last = n.substr(n.rfind('.') + 1);
        if (!word.empty() && (last == word || last == word + "_ms")) {
          best = n;
          named = word.size();
        }
      }
    }
    it = best.empty() ? doc.end() : doc.find(best);
    if (it != doc.end() && named < e.size())
      throw ConfigError(x.where(best, it->second) + ": " + e.substr(named + 1));
    throw ConfigError(filename + ": " + e);
  }
  return c;
}

DaemonConfig load_config(const std::string& path) {
  std::string text;
  try {
    text = toml_doc::read_file(path);
  } catch (const toml_doc::ParseError& e) {
    throw ConfigError(e.what());
  }
  return parse_config(text, path);
}

}  // namespace clutchctl::node
