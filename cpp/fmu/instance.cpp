#include "fmu/instance.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "plant/truck.hpp"

namespace clutchctl::fmu {

namespace {

// The controller type is the `controller` parameter (an FMI Integer), not a leaf.
const std::vector<Leaf<ControllerParams>>& controller_leaves() {
  static const auto l = leaves_of<ControllerParams>({"type"});
  return l;
}
const std::vector<Leaf<PlantParams>>& plant_leaves() {
  static const auto l = leaves_of<PlantParams>({});
  return l;
}

// The controller type a parameter belongs to, from its path (the laws' own parameter structs).
int owner_type(const std::string& name) {
  auto starts = [&](const char* p) { return name.rfind(p, 0) == 0; };
  if (starts("robust.")) return int(ControllerType::Robust);
  if (starts("pid.")) return int(ControllerType::Pid);
  if (starts("smc.")) return int(ControllerType::Smc);
  return 0;
}

template <class P> void add_leaf_vars(std::vector<Var>& vars, const std::vector<Leaf<P>>& leaves) {
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const Leaf<P>& l = leaves[i];
    Var v;
    v.name = l.name;
    v.unit = l.unit;
    v.doc = l.doc;
    v.type = l.type;
    v.causality = Causality::Parameter;
    v.variability = Variability::Fixed;
    v.min = l.min;
    v.max = l.max;
    v.nan_ok = l.nan_ok;
    if constexpr (std::is_same_v<P, ControllerParams>) v.only_type = owner_type(l.name);
    v.get = [i](const Instance& s) { return s.leaf_value(i); };
    v.set = [i](Instance& s, double x) {
      s.value[i] = x;
      s.is_set[i] = 1;
    };
    vars.push_back(std::move(v));
  }
}

using Getter = std::function<double(const Instance&)>;

Var var(const char* name, VarType type, Causality c, Variability v, const char* unit, const char* doc,
        Getter get, int only_type = 0) {
  Var x;
  x.name = name;
  x.type = type;
  x.causality = c;
  x.variability = v;
  x.unit = unit;
  x.doc = doc;
  x.get = std::move(get);
  x.only_type = only_type;
  return x;
}

Var integer_parameter(const char* name, double lo, double hi, const char* doc, Getter get,
                      std::function<void(Instance&, double)> set) {
  Var x = var(name, VarType::Integer, Causality::Parameter, Variability::Fixed, "", doc, std::move(get));
  x.min = lo;
  x.max = hi;
  x.set = std::move(set);
  return x;
}

// valveset and the controller type / plant preset: the preset the unset parameters follow.
void add_preset_choice(std::vector<Var>& v, const char* name, double lo, double hi, const char* doc) {
  v.push_back(integer_parameter(
      "valveset", 1, 2, "Appendix A preset the unset parameters follow",
      [](const Instance& s) { return double(s.valveset); },
      [](Instance& s, double x) { s.valveset = int(x); s.update_preset(); }));
  v.push_back(integer_parameter(
      name, lo, hi, doc, [](const Instance& s) { return double(s.type); },
      [](Instance& s, double x) { s.type = int(x); s.update_preset(); }));
}

Var real_input(const char* name, const char* unit, const char* doc, double ControllerInput::*m) {
  Var x = var(name, VarType::Real, Causality::Input, Variability::Continuous, unit, doc,
              [m](const Instance& s) { return s.in.*m; });
  x.set = [m](Instance& s, double v) { s.in.*m = v; };
  return x;
}

Var out_real(const char* name, const char* unit, const char* doc, double ControllerOutput::*m,
             int only_type = 0) {
  return var(name, VarType::Real, Causality::Output, Variability::Discrete, unit, doc,
             [m](const Instance& s) { return s.out.*m; }, only_type);
}

Var out_discrete(const char* name, VarType type, const char* doc, Getter get, int only_type = 0) {
  return var(name, type, Causality::Output, Variability::Discrete, "", doc, std::move(get), only_type);
}

std::vector<Var> make_controller_vars() {
  std::vector<Var> v;
  add_preset_choice(v, "controller", 1, 6,
                    "1 I (local), 2 II (global), 3 III (dual mode), 4 IV (robust), 5 PID, 6 SMC");
  Var fs = var("full_state", VarType::Boolean, Causality::Parameter, Variability::Fixed, "",
               "use the input x2 instead of the velocity filter's estimate",
               [](const Instance& s) { return s.full_state ? 1.0 : 0.0; });
  fs.set = [](Instance& s, double x) { s.full_state = x != 0.0; };
  v.push_back(std::move(fs));
  add_leaf_vars(v, controller_leaves());

  v.push_back(real_input("x1", "m", "measured piston position", &ControllerInput::x1));
  v.push_back(real_input("p", "Pa", "measured absolute chamber pressure", &ControllerInput::p));
  v.push_back(real_input("x1_ref", "m", "reference position x1*", &ControllerInput::x1_ref));
  v.push_back(real_input("x2", "m/s", "measured velocity (used only with full_state)", &ControllerInput::x2));

  const VarType B = VarType::Boolean, I = VarType::Integer;
  v.push_back(out_discrete("supply_cmd", B, "supply valve command (held over the step)",
                           [](const Instance& s) { return double(s.out.cmd.supply); }));
  v.push_back(out_discrete("exhaust_cmd", B, "exhaust valve command (held over the step)",
                           [](const Instance& s) { return double(s.out.cmd.exhaust); }));
  v.push_back(out_discrete("w", I, "valve input: +1 supply, 0 closed, -1 exhaust",
                           [](const Instance& s) { return double(s.out.cmd.w()); }));
  v.push_back(out_discrete("law", I, "law of the command: 0 off, 1 local, 2 global",
                           [](const Instance& s) { return double(int(s.out.law)); }));
  v.push_back(out_discrete("reason", I, "why the law is off (OffReason; 0 none, 1 dead band, ...)",
                           [](const Instance& s) { return double(int(s.out.reason)); }));
  v.push_back(out_discrete("timing_limited", B, "the valve timing limits changed the command",
                           [](const Instance& s) { return double(s.out.timing_limited); }));
  v.push_back(out_real("x2_hat", "m/s", "velocity the controller used", &ControllerOutput::x2_hat));
  v.push_back(out_real("x3_hat", "J", "p V(x1) from the measurements", &ControllerOutput::x3));
  v.push_back(out_real("x3_err", "J", "x3_hat - x3*", &ControllerOutput::x3_err));
  v.push_back(out_real("z1", "m", "backstepping error z1", &ControllerOutput::z1));
  v.push_back(out_real("z2", "m/s", "backstepping error z2", &ControllerOutput::z2));
  v.push_back(out_real("z3", "J", "backstepping error z3", &ControllerOutput::z3));
  // V1, V2 and s mix units (eqs (4), (14), (17)): no unit.
  v.push_back(out_real("V1", "", "Lyapunov function V1, eq (4)", &ControllerOutput::V1));
  v.push_back(out_real("V2", "", "Lyapunov function V2, eq (14)", &ControllerOutput::V2));
  v.push_back(out_real("s", "", "switching function s, eq (17)", &ControllerOutput::s));
  const int iv = int(ControllerType::Robust);
  v.push_back(out_real("Kl_hat", "N", "IV's estimate of Kl", &ControllerOutput::Kl_hat, iv));
  v.push_back(out_real("Ml_hat", "N/m", "IV's estimate of Ml", &ControllerOutput::Ml_hat, iv));
  v.push_back(out_real("Ll_hat", "1/m", "IV's estimate of Ll", &ControllerOutput::Ll_hat, iv));
  v.push_back(out_real("Fc_hat", "N", "IV's Coulomb friction estimate", &ControllerOutput::Fc_hat, iv));
  v.push_back(out_real("p_eq_std", "Pa", "std of IV's equilibrium pressure at the reference",
                       &ControllerOutput::p_eq_std, iv));
  v.push_back(out_discrete("iv_mode", I, "IV's mode: 0 settle, 1 move, 2 pulse, 3 hold, 4 release",
                           [](const Instance& s) { return double(int(s.out.mode)); }, iv));
  return v;
}

// Plant outputs read the plant, which exists from the end of initialisation on (0 before).
Var plant_out(const char* name, VarType type, Variability var_, const char* unit, const char* doc,
              std::function<double(const Plant&, const Measurement&)> f) {
  return var(name, type, Causality::Output, var_, unit, doc,
             [f](const Instance& s) { return s.plant ? f(*s.plant, s.y) : 0.0; });
}

std::vector<Var> make_plant_vars() {
  std::vector<Var> v;
  add_preset_choice(v, "preset", 0, 2, "plant preset the unset parameters follow: 0 paper, 1 realistic, 2 truck");
  add_leaf_vars(v, plant_leaves());

  for (auto [name, which, doc] : {std::tuple{"supply_cmd", 0, "supply valve command (held over the step)"},
                                  std::tuple{"exhaust_cmd", 1, "exhaust valve command (held over the step)"}}) {
    Var x = var(name, VarType::Boolean, Causality::Input, Variability::Discrete, "", doc,
                [which = which](const Instance& s) { return double(which ? s.cmd.exhaust : s.cmd.supply); });
    x.set = [which = which](Instance& s, double b) { (which ? s.cmd.exhaust : s.cmd.supply) = b != 0.0; };
    v.push_back(std::move(x));
  }

  const auto C = Variability::Continuous, D = Variability::Discrete;
  const VarType R = VarType::Real, B = VarType::Boolean;
  v.push_back(plant_out("x1", R, C, "m", "piston position", [](const Plant& p, const Measurement&) { return p.state()(0); }));
  v.push_back(plant_out("x2", R, C, "m/s", "piston velocity", [](const Plant& p, const Measurement&) { return p.state()(1); }));
  v.push_back(plant_out("x3", R, C, "J", "p V(x1)", [](const Plant& p, const Measurement&) { return p.state()(2); }));
  v.push_back(plant_out("p", R, C, "Pa", "absolute chamber pressure", [](const Plant& p, const Measurement&) { return p.pressure(); }));
  v.push_back(plant_out("x1_meas", R, D, "m", "measured position (noise, quantisation)",
                        [](const Plant&, const Measurement& y) { return y.x1; }));
  v.push_back(plant_out("p_meas", R, D, "Pa", "measured pressure (noise, quantisation)",
                        [](const Plant&, const Measurement& y) { return y.p; }));
  v.push_back(plant_out("ps", R, C, "Pa", "supply pressure, absolute (the tank's, else model.PS)",
                        [](const Plant& p, const Measurement&) { return p.supply_pressure(); }));
  v.push_back(plant_out("air_in", R, C, "kg", "air supplied so far", [](const Plant& p, const Measurement&) { return p.air_in(); }));
  v.push_back(plant_out("air_out", R, C, "kg", "air exhausted so far", [](const Plant& p, const Measurement&) { return p.air_out(); }));
  v.push_back(plant_out("supply_open", B, D, "", "supply valve open (physical)",
                        [](const Plant& p, const Measurement&) { return double(p.supply_open()); }));
  v.push_back(plant_out("exhaust_open", B, D, "", "exhaust valve open (physical)",
                        [](const Plant& p, const Measurement&) { return double(p.exhaust_open()); }));
  return v;
}

const char* type_name(VarType t) {
  switch (t) {
    case VarType::Real: return "Real";
    case VarType::Integer: return "Integer";
    case VarType::Boolean: return "Boolean";
  }
  return "?";
}

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

// Locale-independent and exact for the shortest round-trip text Python writes.
double parse_number(const std::string& key, const std::string& text) {
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto r = std::from_chars(text.data(), end, v);
  if (r.ec != std::errc() || r.ptr != end)
    throw std::invalid_argument("clutchctl.cfg: " + key + " = '" + text + "' is not a number");
  return v;
}

std::string g17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

}  // namespace

const std::vector<Var>& variables(Kind kind) {
  static const std::vector<Var> c = make_controller_vars();
  static const std::vector<Var> p = make_plant_vars();
  return kind == Kind::Controller ? c : p;
}

Instance::Instance(const std::string& config) : config_(config) { configure(config); }

void Instance::configure(const std::string& config) {
  std::vector<std::pair<std::string, std::string>> kv;
  bool have_kind = false;
  std::size_t pos = 0;
  while (pos <= config.size()) {
    std::size_t nl = config.find('\n', pos);
    if (nl == std::string::npos) nl = config.size();
    std::string line = config.substr(pos, nl - pos);
    pos = nl + 1;
    line = trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("clutchctl.cfg: '" + line + "' is not name = value");
    const std::string key = trim(line.substr(0, eq)), val = trim(line.substr(eq + 1));
    if (key == "kind") {
      if (val != "controller" && val != "plant")
        throw std::invalid_argument("clutchctl.cfg: kind must be controller or plant, got '" + val + "'");
      kind = val == "controller" ? Kind::Controller : Kind::Plant;
      have_kind = true;
    } else if (key == "guid") {
      guid = val;
    } else {
      kv.emplace_back(key, val);
    }
  }
  if (!have_kind) throw std::invalid_argument("clutchctl.cfg: no kind = controller / plant line");
  type = kind == Kind::Controller ? int(ControllerType::Combined) : int(PlantPreset::Paper);
  const std::size_t n = kind == Kind::Controller ? controller_leaves().size() : plant_leaves().size();
  value.assign(n, 0.0);
  is_set.assign(n, 0);
  update_preset();
  const auto& vars = variables(kind);
  // The preset choice first, so that every other value applies on top of it.
  for (int pass = 0; pass < 2; ++pass)
    for (const auto& [key, val] : kv) {
      const bool choice = key == "valveset" || key == "controller" || key == "preset";
      if (choice != (pass == 0)) continue;
      std::size_t vr = 0;
      while (vr < vars.size() && vars[vr].name != key) ++vr;
      if (vr == vars.size() || vars[vr].causality != Causality::Parameter)
        throw std::invalid_argument("clutchctl.cfg: '" + key + "' is not a parameter of this FMU");
      const std::string err = set(unsigned(vr), vars[vr].type, parse_number(key, val));
      if (!err.empty()) throw std::invalid_argument("clutchctl.cfg: " + err);
    }
  period_ = period();
}

void Instance::update_preset() {
  if (kind == Kind::Controller) cpreset = valveset_controller(valveset, ControllerType(type));
  else ppreset = valveset_plant(valveset, PlantPreset(type));
}

double Instance::leaf_value(std::size_t i) const {
  if (is_set[i]) return value[i];
  return kind == Kind::Controller ? controller_leaves()[i].get(cpreset) : plant_leaves()[i].get(ppreset);
}

double Instance::period() const {
  const auto& vars = variables(kind);
  for (const Var& v : vars)
    if (v.name == "period") return v.get(*this);
  return 1e-3;
}

std::string Instance::set(unsigned vr, VarType t, double x) {
  const auto& vars = variables(kind);
  if (vr >= vars.size()) return "no variable with valueReference " + std::to_string(vr);
  const Var& v = vars[vr];
  if (v.type != t) return v.name + " is a " + type_name(v.type) + ", not a " + type_name(t);
  if (!v.set) return v.name + " is an output: it cannot be set";
  if (v.causality == Causality::Parameter && mode != Mode::Instantiated && mode != Mode::Initialization)
    return "parameter " + v.name + " is fixed: set it before fmi2ExitInitializationMode";
  if (mode == Mode::Terminated) return v.name + ": the instance is terminated";
  if (t == VarType::Integer && !(x >= v.min && x <= v.max))
    return v.name + " must be in [" + g17(v.min) + ", " + g17(v.max) + "] (got " + g17(x) + ")";
  v.set(*this, x);
  return {};
}

std::string Instance::get(unsigned vr, VarType t, double& x) const {
  const auto& vars = variables(kind);
  if (vr >= vars.size()) return "no variable with valueReference " + std::to_string(vr);
  const Var& v = vars[vr];
  if (v.type != t) return v.name + " is a " + type_name(v.type) + ", not a " + type_name(t);
  x = v.get(*this);
  return {};
}

std::string Instance::setup_experiment(double t0) {
  if (mode != Mode::Instantiated) return "fmi2SetupExperiment is allowed only after fmi2Instantiate";
  if (!std::isfinite(t0)) return "startTime must be finite";
  start_time = t0;
  return {};
}

std::string Instance::enter_initialization() {
  if (mode != Mode::Instantiated) return "fmi2EnterInitializationMode is allowed only after fmi2Instantiate";
  mode = Mode::Initialization;
  return {};
}

std::string Instance::exit_initialization() {
  if (mode != Mode::Initialization) return "fmi2ExitInitializationMode outside initialisation mode";
  // The parameters as the preset with the set values on top, validated by the core.
  try {
    if (kind == Kind::Controller) {
      ControllerParams cp = cpreset;
      cp.type = ControllerType(type);
      const auto& leaves = controller_leaves();
      for (std::size_t i = 0; i < leaves.size(); ++i)
        if (is_set[i]) leaves[i].set(cp, value[i]);
      ctl.emplace(cp);  // throws std::invalid_argument with validate()'s message
      out = ControllerOutput{};
      period_ = cp.period;
    } else {
      PlantParams pp = ppreset;
      const auto& leaves = plant_leaves();
      for (std::size_t i = 0; i < leaves.size(); ++i)
        if (is_set[i]) leaves[i].set(pp, value[i]);
      plant.emplace(pp);
      y = plant->measure();  // the sample of period 0, as the closed loop takes it
      period_ = pp.period;
    }
  } catch (const std::invalid_argument& e) {
    return std::string("invalid parameters: ") + e.what();
  }
  k = 0;
  mode = Mode::Step;
  return {};
}

const char* Instance::do_step(double t, double h) noexcept {
  if (mode != Mode::Step) return "fmi2DoStep before fmi2ExitInitializationMode or after fmi2Terminate";
  // Whole periods only: the tick is the model. The tolerances absorb a master's summed times.
  const double n_real = h / period_;
  const long long n = std::llround(n_real);
  if (n < 1 || std::fabs(n_real - double(n)) > 1e-6) return "communicationStepSize must be a whole number of periods";
  if (std::fabs(t - time()) > 1e-6 * period_) return "currentCommunicationPoint is not the FMU's time";
  if (kind == Kind::Controller) {
    // Each tick samples the inputs as set at the step's start (held for a longer step).
    ControllerInput u = in;
    u.has_x2 = full_state;
    if (!full_state) u.x2 = 0.0;
    for (long long i = 0; i < n; ++i) out = ctl->step(u);
  } else {
    // The command is held over the step; a sample is drawn every period, so that the noise
    // stream does not depend on the step size.
    for (long long i = 0; i < n; ++i) {
      plant->step(cmd);
      y = plant->measure();
    }
  }
  k += n;
  return nullptr;
}

std::string Instance::terminate() {
  if (mode != Mode::Step && mode != Mode::Initialization) return "fmi2Terminate outside step mode";
  mode = Mode::Terminated;
  return {};
}

void Instance::reset() {
  Instance fresh(config_);
  *this = std::move(fresh);
}

std::string Instance::describe() const {
  std::string text = "period\t" + g17(period()) + "\n";
  const auto& vars = variables(kind);
  for (std::size_t vr = 0; vr < vars.size(); ++vr) {
    const Var& v = vars[vr];
    if (kind == Kind::Controller && v.only_type && v.only_type != type) continue;
    static const char* const kCausality[] = {"parameter", "input", "output"};
    static const char* const kVariability[] = {"fixed", "continuous", "discrete"};
    const bool start = v.causality != Causality::Output;
    const bool range = !v.nan_ok && v.type != VarType::Boolean;
    auto bound = [&](double b) { return range && std::isfinite(b) ? g17(b) : std::string(); };
    text += "var\t" + std::to_string(vr) + "\t" + v.name + "\t" + type_name(v.type) + "\t" +
           kCausality[int(v.causality)] + "\t" + kVariability[int(v.variability)] + "\t" + v.unit + "\t" +
           (start ? g17(v.get(*this)) : std::string()) + "\t" + bound(v.min) + "\t" + bound(v.max) + "\t" +
           v.doc + "\n";
  }
  return text;
}

}  // namespace clutchctl::fmu
