// clutchd's configuration: presets and overrides, and one clear error naming key and line.
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <type_traits>
#include <utility>

#include "check.hpp"
#include "node/calibration_file.hpp"
#include "node/config.hpp"
#include "node/toml_doc.hpp"

using namespace clutchctl;
using namespace clutchctl::node;

namespace {
// The error message of parsing `text`, "" if it parsed.
std::string error_of(const std::string& text) {
  try {
    parse_config(text, "clutch.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }
}  // namespace

TEST_CASE("defaults: valveset 1, controller III, DBC IDs, hold, auto recovery") {
  const DaemonConfig c = parse_config("", "empty.toml");
  CHECK(c.valveset == 1);
  CHECK(c.node.controller.type == ControllerType::Combined);
  CHECK(c.node.ids.sensor == 0x100 && c.node.ids.status == 0x180);
  CHECK(c.node.safe_state == SafeState::Hold);
  CHECK(c.node.recovery == Recovery::Auto);
  CHECK_CLOSE(c.node.sensor_timeout, 5e-3, 0, 1e-15);
  CHECK(c.rt.priority == 80 && c.rt.lock_memory);
  CHECK(c.rt.cpu_dma_latency_us == 0);  // PM QoS held, as cyclictest does by default
  CHECK(c.rt.warm_us == 50);            // the tick rehearsed 50 us before its deadline
}

TEST_CASE("the preset comes first, overrides apply on top in any order") {
  const DaemonConfig c = parse_config(
      "[controller.timing]\nmin_on = 0.002\n[controller]\neps = 1e-5\nvalveset = 2\ntype = \"II\"\n"
      "[controller.gains]\nk = 12.5\n[can]\nsensor_id = 0x120\n[safety]\nsafe_state = \"exhaust\"\n"
      "sensor_timeout_ms = 8\nrecovery = \"enable_toggle\"\n[status]\nperiod_ms = 20\n[rt]\npriority = 0\n"
      "cpu_dma_latency_us = -1\nwarm_us = 0\n",
      "x.toml");
  CHECK(c.valveset == 2);
  CHECK(c.node.controller.type == ControllerType::Global);
  CHECK_CLOSE(c.node.controller.timing.min_open_interval, 20e-3, 0, 1e-15);  // valveset 2 preset
  CHECK_CLOSE(c.node.controller.timing.min_on, 2e-3, 0, 1e-15);
  CHECK_CLOSE(c.node.controller.eps, 1e-5, 0, 1e-20);
  CHECK_CLOSE(c.node.controller.gains.k, 12.5, 0, 0);
  CHECK(c.node.ids.sensor == 0x120);
  CHECK(c.node.safe_state == SafeState::Exhaust);
  CHECK(c.node.recovery == Recovery::EnableToggle);
  CHECK_CLOSE(c.node.sensor_timeout, 8e-3, 0, 1e-15);
  CHECK(c.node.status_every == 20);
  CHECK(c.rt.priority == 0);
  CHECK(c.rt.cpu_dma_latency_us == -1);
  CHECK(c.rt.warm_us == 0);
}

TEST_CASE("errors name the file, the line and the key") {
  std::string e = error_of("[controller]\n\nepss = 1\n");
  CHECK(has(e, "clutch.toml:3: controller.epss: unknown key"));
  CHECK(has(e, "eps"));  // the hint lists the known keys of the table
  e = error_of("[nonsense]\nx = 1\n");
  CHECK(has(e, "clutch.toml:2: nonsense.x: unknown key"));
  e = error_of("[safety]\nsensor_timeout_ms = \"5\"\n");
  CHECK(has(e, "clutch.toml:2: safety.sensor_timeout_ms: expected a number"));
  e = error_of("[safety]\nsensor_timeout_ms = 0.1\n");
  CHECK(has(e, "clutch.toml:2: safety.sensor_timeout_ms: must be in 1..10000 ms"));
  e = error_of("[safety]\nsafe_state = \"open\"\n");
  CHECK(has(e, "clutch.toml:2: safety.safe_state: must be \"hold\" or \"exhaust\""));
  e = error_of("[controller]\nvalveset = 3\n");
  CHECK(has(e, "clutch.toml:2: controller.valveset: must be in 1..2"));
  e = error_of("[controller]\ntype = \"V\"\n");
  CHECK(has(e, "clutch.toml:2: controller.type: must be \"I\", \"II\", \"III\", \"IV\", \"PID\" or \"SMC\""));
  e = error_of("[can]\nsensor_id = 0x800\n");
  CHECK(has(e, "clutch.toml:2: can.sensor_id: must be in 0..2047"));
  e = error_of("[rt]\nwarm_us = 600\n");  // more than half the period
  CHECK(has(e, "clutch.toml:2: rt.warm_us: must be in 0..500"));
  e = error_of("[rt]\nlock_memory = 1\n");
  CHECK(has(e, "clutch.toml:2: rt.lock_memory: expected true or false"));
  e = error_of("[rt]\ncpu_dma_latency_us = -2\n");
  CHECK(has(e, "clutch.toml:2: rt.cpu_dma_latency_us: must be in -1..1000000"));
  e = error_of("[status]\nperiod_ms = 2.5\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: expected a whole number"));
  // Syntax errors come from the parser with the line.
  e = error_of("[controller]\neps 1e-5\n");
  CHECK(has(e, "clutch.toml:2: expected key = value"));
  e = error_of("[controller]\neps = 1\neps = 2\n");
  CHECK(has(e, "clutch.toml:3: duplicate key controller.eps"));
}

TEST_CASE("cross-field checks name the key and its line") {
  std::string e = error_of("[controller.gains]\n# tuned\nk = -3\n");
  CHECK(has(e, "clutch.toml:3: controller.gains.k: must be in (0, 1e+06] 1/s"));
  e = error_of("[controller.timing]\nmin_on = 20\n");
  CHECK(has(e, "clutch.toml:2: controller.timing.min_on: must be in [0, 10] s"));
  e = error_of("[controller.model]\nA = 0\n");
  CHECK(has(e, "clutch.toml:2: controller.model.A"));
  e = error_of("[controller]\nperiod = 0.002\n");
  CHECK(has(e, "clutch.toml:2: controller.period: must be 0.001 s"));
  e = error_of("[can]\nstatus_id = 0x100\n");
  CHECK(has(e, "clutch.toml: the six CAN IDs must differ"));
  e = error_of("[can]\nload_estimate_id = 0x180\n");
  CHECK(has(e, "clutch.toml: the six CAN IDs must differ"));
}

TEST_CASE("plausible ranges beyond the coded ranges are refused, naming the key") {
  // 30 bar would decode saturated as 20.97 bar and pass a 25 bar limit; -9 mm as -2 mm.
  std::string e = error_of("[controller]\np_meas_max = 25e5\n");
  CHECK(has(e, "clutch.toml:2: controller.p_meas_max: must be below 20.9715 bar"));
  e = error_of("[controller]\n# wide\nx1_meas_min = -0.0025\n");
  CHECK(has(e, "clutch.toml:3: controller.x1_meas_min: must be above -2 mm"));
  e = error_of("[controller]\nx1_meas_max = 0.031\n");
  CHECK(has(e, "clutch.toml:2: controller.x1_meas_max: must be below 30.767 mm"));
  e = error_of("[controller]\np_meas_min = 0\n");
  CHECK(has(e, "clutch.toml:2: controller.p_meas_min: must be above 0 bar"));
  e = error_of("[controller.model]\nx1_max = 0.035\n");
  CHECK(has(e, "clutch.toml:2: controller.model.x1_max: must be below 30.767 mm"));
  // Just inside is fine.
  const DaemonConfig c = parse_config("[controller]\np_meas_max = 20.9e5\nx1_meas_min = -0.0019\n", "x.toml");
  CHECK_CLOSE(c.node.controller.p_meas_max, 20.9e5, 0, 0);
}

TEST_CASE("stale_hold_ticks: default 1, must end before the sensor timeout") {
  CHECK(parse_config("", "x.toml").node.stale_hold_ticks == 1);
  CHECK(parse_config("[safety]\nstale_hold_ticks = 0\n", "x.toml").node.stale_hold_ticks == 0);
  CHECK(parse_config("[safety]\nstale_hold_ticks = 19\nsensor_timeout_ms = 20\n", "x.toml").node.stale_hold_ticks == 19);
  std::string e = error_of("[safety]\nsensor_timeout_ms = 5\nstale_hold_ticks = 5\n");
  CHECK(has(e, "clutch.toml:3: safety.stale_hold_ticks: must be in 0..4"));
  e = error_of("[safety]\nstale_hold_ticks = -1\n");
  CHECK(has(e, "clutch.toml:2: safety.stale_hold_ticks: must be in 0..9999"));
  // Set by default only: the message names the field, without a line.
  e = error_of("[safety]\nsensor_timeout_ms = 1\n");
  CHECK(has(e, "clutch.toml: stale_hold_ticks must be in 0..0"));
}

TEST_CASE("trailing garbage and misplaced underscores in a number name the key") {
  // A NUL ends a C string: "5\0garbage" must not read as 5.
  std::string e = error_of(std::string("[status]\nperiod_ms = 5\0garbage\n", 31));
  CHECK(has(e, "clutch.toml:2: control character 0x00"));
  e = error_of("[status]\nperiod_ms = 5garbage\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: not a number"));
  e = error_of("[status]\nperiod_ms = _1__0_\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: '_' must sit between two digits"));
  e = error_of("[status]\nperiod_ms = 1__0\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: '_' must sit between two digits"));
  e = error_of("[controller]\neps = 1e-5_\n");
  CHECK(has(e, "clutch.toml:2: controller.eps: '_' must sit between two digits"));
  // Between digits it is TOML's separator.
  CHECK(parse_config("[status]\nperiod_ms = 1_0\n", "x.toml").node.status_every == 10);
  CHECK(parse_config("[can]\nsensor_id = 0x1_20\n", "x.toml").node.ids.sensor == 0x120);
}

TEST_CASE("a misplaced underscore: hex digits count as digits only after a 0x or 0X prefix") {
  // In 0x1_a0 the '_' sits between the hex digits 1 and a: TOML's separator. TOML's prefix is
  // 0x only: 0X1_A0 is not a number, but not for its '_' (between two hex digits). Without the
  // prefix (1x1_a0, Ox1_a0 with a letter O, a lone "0x") the literal is judged as decimal, and
  // a '_' next to a letter is reported as such.
  CHECK(parse_config("[can]\nsensor_id = 0x1_a0\n", "x.toml").node.ids.sensor == 0x1a0);
  std::string e = error_of("[can]\nsensor_id = 0X1_A0\n");
  CHECK(has(e, "clutch.toml:2: can.sensor_id: not a number, boolean or \"string\": 0X1_A0"));
  e = error_of("[can]\nsensor_id = 1x1_a0\n");
  CHECK(has(e, "clutch.toml:2: can.sensor_id: '_' must sit between two digits: 1x1_a0"));
  e = error_of("[can]\nsensor_id = Ox1_a0\n");
  CHECK(has(e, "clutch.toml:2: can.sensor_id: '_' must sit between two digits: Ox1_a0"));
  e = error_of("[can]\nsensor_id = 0x\n");
  CHECK(has(e, "clutch.toml:2: can.sensor_id: not a number, boolean or \"string\": 0x"));
}

TEST_CASE("TOML beyond the old subset: toml++ reads it, each key still checks its type") {
  // Inline tables, dotted keys, escapes and 'literal' strings are TOML 1.0 and mean what they say.
  CHECK_CLOSE(parse_config("controller = {eps = 1e-5}\n", "x.toml").node.controller.eps, 1e-5, 0, 0);
  CHECK(parse_config("[controller]\ngains.k = 12.5\n", "x.toml").node.controller.gains.k == 12.5);
  CHECK(parse_config("[robust]\nstate_file = \"/tmp/a\\\"b\"\n", "x.toml").robust_state_file == "/tmp/a\"b");
  CHECK(parse_config("[robust]\nstate_file = '/tmp/x'\n", "x.toml").robust_state_file == "/tmp/x");
  // Values of kinds no key takes: the key's type error, with the value as written.
  std::string e = error_of("[status]\nperiod_ms = [5, 6]\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: expected a whole number, got [5, 6]"));
  e = error_of("[rt]\npriority = 1979-05-27\n");
  CHECK(has(e, "clutch.toml:2: rt.priority: expected a whole number, got 1979-05-27"));
  e = error_of("[controller]\ngains = {}\n");
  CHECK(has(e, "clutch.toml:2: controller.gains: unknown key"));
  e = error_of("[[rt]]\npriority = 1\n");
  CHECK(has(e, "clutch.toml:1: rt: unknown key"));
  // A quoted key with a dot would be ambiguous in "table.key": refused.
  e = error_of("\"status.period_ms\" = 5\n");
  CHECK(has(e, "clutch.toml:1: bad key 'status.period_ms'"));
  // A table opened twice is a TOML error, with its line.
  e = error_of("[rt]\npriority = 1\n[rt]\nlock_memory = true\n");
  CHECK(has(e, "clutch.toml:3: ") && has(e, "redefine"));
  // Anything toml++ refuses starts with the file and the line (clutchd's one line).
  e = error_of("[controller]\neps = \"abc\n");
  CHECK(has(e, "clutch.toml:2: controller.eps: "));
  e = error_of("[status]\nperiod_ms = 05\n");
  CHECK(has(e, "clutch.toml:2: status.period_ms: not a number"));
  CHECK(parse_config("[ \"rt\" ]\npriority = 1\n", "x.toml").rt.priority == 1);
  CHECK(parse_config("[robust]  # \xC3\xBC\nstate_file = \"/tmp/\xC3\xBC.toml\"  # \xC3\xBC\n", "x.toml")
            .robust_state_file == "/tmp/\xC3\xBC.toml");
}

TEST_CASE("text on which toml++ 3.3.0 has undefined behaviour is a clean ConfigError (issue 22)") {
  // Text on which Debian's toml++ 3.3.0 reaches undefined behaviour (found by fuzz_config; the
  // bundled toml++ refuses each cleanly, third_party/tomlplusplus/README.md): a non-ASCII byte
  // where the parser asks whether it is whitespace (__builtin_unreachable), a '}' as an array's
  // first value and table names that start badly (false assertions). {text, where}:
  const std::pair<const char*, const char*> cases[] = {
      {"# r\xC3\xA9glage\n[contr\xC3\xB4le]\n", "clutch.toml:2: "},
      {"[rt]\npriority = 5\xCF\xAF\n", "clutch.toml:2: "},
      {"s = \"\"\"\\\n\xC2\xA7\"\"\"\n", "clutch.toml:"},  // upstream issue 190's document
      {"a = 1x'\xC3\xA9\n", "clutch.toml:1: "},
      {"a = 1x'\xC3\xA9", "clutch.toml:1: "},
      {"a = [}", "clutch.toml:1: "},
      {"[rt]\na = [ # c\n }\n", "clutch.toml:3: "},
      {"[rt]\npriority = 1\n[#olvIV\"\n", "clutch.toml:3: "},
      {"[[=]]\n", "clutch.toml:1: "},
      {"[[[1]]]\n", "clutch.toml:1: "},
  };
  for (const auto& [text, where] : cases) CHECK(has(error_of(text), where));
}

TEST_CASE("every fuzz_config input that once crashed (fuzz/corpus/fuzz_config/regress_*) is a ConfigError") {
  // In every ctest build, the sanitizer one included: not only in the fuzz build.
  const std::string dir = CLUTCHCTL_SOURCE_DIR "/fuzz/corpus/fuzz_config";
  int n = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("regress_", 0) != 0) continue;
    ++n;
    const std::string text = toml_doc::read_file(entry.path().string());
    try {
      parse_config(text, name);
      CHECK(false);  // each one is malformed
    } catch (const ConfigError& e) {
      CHECK(std::string(e.what()).rfind(name + ":", 0) == 0);
    }
  }
  CHECK(n >= 4);
}

TEST_CASE("a file that cannot be read is a ConfigError naming the file") {
  try {
    load_config(CLUTCHCTL_SOURCE_DIR "/deploy");  // a directory: fopen succeeds, reading fails
    CHECK(false);
  } catch (const ConfigError& e) {
    CHECK(has(e.what(), CLUTCHCTL_SOURCE_DIR "/deploy: cannot read the file: Is a directory"));
  }
}

TEST_CASE("a missing file is a clear error; the shipped example parses") {
  try {
    load_config("/nonexistent/clutch.toml");
    CHECK(false);
  } catch (const ConfigError& e) {
    CHECK(has(e.what(), "/nonexistent/clutch.toml: cannot open"));
  }
  const DaemonConfig c = load_config(CLUTCHCTL_SOURCE_DIR "/deploy/clutch.toml");
  CHECK(c.valveset == 1);
  CHECK(c.node.safe_state == SafeState::Hold);
}

namespace {
// "<prefix>.<field>" for every plain field of S, nested structs recursively.
template <class S> void collect(std::set<std::string>& out, const std::string& prefix) {
  S::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    if constexpr (std::is_class_v<V>) collect<V>(out, prefix + "." + f.name);
    else out.insert(prefix + "." + f.name);
  });
}
}  // namespace

TEST_CASE("every key is documented in docs/DEPLOY.md or (the node's, generated) docs/PARAMETERS.md") {
  auto read = [](const char* path) {
    std::string doc;
    if (FILE* f = std::fopen(path, "rb")) {
      char b[4096];
      std::size_t n;
      while ((n = std::fread(b, 1, sizeof b, f)) > 0) doc.append(b, n);
      std::fclose(f);
    }
    return doc;
  };
  const std::string doc = read(CLUTCHCTL_SOURCE_DIR "/docs/DEPLOY.md");
  const std::string params = read(CLUTCHCTL_SOURCE_DIR "/docs/PARAMETERS.md");
  CHECK(!doc.empty() && !params.empty());
  for (const std::string& k : config_keys())
    if (!has(doc, "`" + k + "`") && !has(params, "`" + k + "`")) {
      std::printf("  undocumented: %s\n", k.c_str());
      CHECK(false);
    }
}

TEST_CASE("the node's keys are ControllerNodeConfig's fields, each under its described key") {
  std::set<std::string> described;
  ControllerNodeConfig::for_each_field([&](const FieldInfo& f, auto mp) {
    using V = member_t<decltype(mp)>;
    CHECK(f.key != nullptr);
    if constexpr (std::is_class_v<V>) {
      if (std::string(f.name) != "controller") collect<V>(described, f.key);
    } else {
      described.insert(f.key);
    }
  });
  std::set<std::string> keys;
  for (const std::string& k : config_keys())
    if (k.rfind("safety.", 0) == 0 || k == "status.period_ms") keys.insert(k);
  CHECK(keys == described);
  CHECK(described.count("safety.tracking.error_band") && described.count("safety.drift.leak_rate") &&
        described.count("safety.escalation.bus_limit") && described.count("safety.sensor_timeout_ms"));
  // A key in ms sets its field in s; an out-of-range value is refused in the key's unit.
  const DaemonConfig c = parse_config("[safety]\nsensor_timeout_ms = 7\n[status]\nperiod_ms = 20\n", "x.toml");
  CHECK_CLOSE(c.node.sensor_timeout, 7e-3, 1e-12, 0);
  CHECK(c.node.status_every == 20);
  std::string e;
  try {
    parse_config("[safety.tracking]\nerror_band = 0.5\n", "x.toml");
  } catch (const ConfigError& x) {
    e = x.what();
  }
  CHECK(has(e, "x.toml:2: safety.tracking.error_band: must be in (0, 0.025] m"));
}

TEST_CASE("the controller.* keys are the ControllerParams fields, each setting its field") {
  std::set<std::string> fields;
  collect<ControllerParams>(fields, "controller");
  CHECK(fields.count("controller.robust.valves.dead_time") && fields.count("controller.pid.kp") &&
        fields.count("controller.smc.phi"));
  std::set<std::string> keys;
  for (const std::string& k : config_keys())
    if (k.rfind("controller.", 0) == 0 && k != "controller.valveset" && k != "controller.belief") keys.insert(k);
  CHECK(keys == fields);
  CHECK(!keys.count("controller.umax"));  // not a parameter of the tick
  const DaemonConfig c = parse_config(
      "[controller]\nnear_zero = 1e-4\n[controller.model]\nKl = 4500\n[controller.gains]\nlambda2 = 2\n"
      "[controller.timing]\nshared_interval = true\n", "x.toml");
  CHECK(c.node.controller.near_zero == 1e-4 && c.node.controller.model.Kl == 4500.0);
  CHECK(c.node.controller.gains.lambda2 == 2.0 && c.node.controller.timing.shared_interval);
}

TEST_CASE("controller IV, PID and SMC: the type, their presets and their keys") {
  const ControllerParams t2 = valveset_controller(2, ControllerType::Robust);
  DaemonConfig c = parse_config("[controller]\nvalveset = 2\ntype = \"IV\"\n", "x.toml");
  CHECK(c.node.controller.type == ControllerType::Robust);
  // The preset first: Table II's valves of valveset II, then overrides on top.
  CHECK_CLOSE(c.node.controller.robust.valves.dead_time, t2.robust.valves.dead_time, 0, 0);
  CHECK(c.node.controller.robust.valves.orifice);
  c = parse_config("[controller]\ntype = \"robust\"\n[controller.robust]\nfine_tol = 0.1e-3\nrest_window = 12\n"
                   "adapt_valves = false\n[controller.robust.valves]\ndead_time = 1e-3\n", "x.toml");
  CHECK_CLOSE(c.node.controller.robust.fine_tol, 0.1e-3, 0, 0);
  CHECK(c.node.controller.robust.rest_window == 12 && !c.node.controller.robust.adapt_valves);
  CHECK_CLOSE(c.node.controller.robust.valves.dead_time, 1e-3, 0, 0);
  CHECK(c.node.controller.robust.valves.orifice);  // the rest of the preset stays
  c = parse_config("[controller]\ntype = \"PID\"\n[controller.pid]\nkp = 3e7\nframe = 10\n", "x.toml");
  CHECK(c.node.controller.type == ControllerType::Pid);
  CHECK_CLOSE(c.node.controller.pid.kp, 3e7, 0, 0);
  CHECK(c.node.controller.pid.frame == 10);
  CHECK_CLOSE(c.node.controller.pid.duty_gain, valveset_controller(1, ControllerType::Pid).pid.duty_gain, 0, 0);
  c = parse_config("[controller]\ntype = \"smc\"\n[controller.smc]\nphi = 0.5\n", "x.toml");
  CHECK(c.node.controller.type == ControllerType::Smc);
  CHECK_CLOSE(c.node.controller.smc.phi, 0.5, 0, 0);
  // Configured III: IV and the baselines still get their presets (a type request may pick them).
  c = parse_config("[controller]\nvalveset = 2\n", "x.toml");
  CHECK(c.node.controller.type == ControllerType::Combined);
  CHECK_CLOSE(c.node.controller.robust.valves.dead_time, t2.robust.valves.dead_time, 0, 0);
  CHECK_CLOSE(c.node.controller.pid.kp, valveset_controller(2, ControllerType::Pid).pid.kp, 0, 0);
  CHECK(c.robust_state_file == "/var/lib/clutchd/robust_state.toml");
  CHECK(parse_config("[robust]\nstate_file = \"/tmp/x.toml\"\n", "x.toml").robust_state_file == "/tmp/x.toml");
  CHECK(parse_config("[can]\nload_estimate_id = 0x190\n", "x.toml").node.ids.load_estimate == 0x190);
}

TEST_CASE("bad values of IV's and the baselines' keys name the key and its line") {
  std::string e = error_of("[controller]\ntype = \"IV\"\n[controller.robust]\nfine_tol = -1\n");
  CHECK(has(e, "clutch.toml:4: controller.robust.fine_tol: must be in (0, 0.1] m"));
  e = error_of("[controller.robust]\n\nforgetting = 1.5\n");  // checked although III is configured
  CHECK(has(e, "clutch.toml:3: controller.robust.forgetting: must be in (0.5, 1]"));
  e = error_of("[controller.robust.valves]\nkappa = 3\n");
  CHECK(has(e, "clutch.toml:2: controller.robust.valves.kappa: must be in (1, 2)"));
  e = error_of("[controller.robust]\nrest_window = 2.5\n");
  CHECK(has(e, "clutch.toml:2: controller.robust.rest_window: expected a whole number"));
  e = error_of("[controller.robust]\nrest_window = 99\n");
  CHECK(has(e, "clutch.toml:2: controller.robust.rest_window: must be in [2, 32]"));
  e = error_of("[controller.robust]\nfine = 1\n");
  CHECK(has(e, "clutch.toml:2: controller.robust.fine: expected true or false"));
  e = error_of("[controller]\ntype = \"PID\"\n[controller.pid]\nkp = -1\n");
  CHECK(has(e, "clutch.toml:4: controller.pid.kp: must be in [0, 1e+11] Pa/m"));
  e = error_of("[controller.smc]\nphi_off = 0.9\nphi = 0.4\n");
  CHECK(has(e, "clutch.toml:2: controller.smc.phi_off: must be in [0, phi]"));
  e = error_of("[robust]\nstate_file = 3\n");
  CHECK(has(e, "clutch.toml:2: robust.state_file: expected a \"string\""));
  e = error_of("[robust]\nstate = \"x\"\n");
  CHECK(has(e, "clutch.toml:2: robust.state: unknown key; [robust] knows state_file"));
}

TEST_MAIN()

namespace {
// `text` as a file in the temporary directory; load_calibrated_plant's result or its error.
std::string write_clutch(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}
std::string calibration_error(const std::string& path) {
  try {
    load_calibrated_plant(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("clutch.toml: [plant] over the base preset, numbers as floats or integers, bad values named") {
  const std::string head = "[calibration]\nvalveset = 2\nbase = \"truck\"\n";
  const std::string path = write_clutch("clutchctl_test_config_clutch.toml",
      head + "[plant]\numax_supply = 0.0125\nsupply_open_delay = 0.006\nflow = 0\n"
             "[plant.model]\nKl = 6000\nMl = 21000.5\n[plant.friction]\nenabled = true\nFc = 180.0\n");
  const CalibratedPlant c = load_calibrated_plant(path);
  const PlantParams base = valveset_plant(2, PlantPreset::Truck);
  CHECK(c.valveset == 2);
  CHECK(c.plant.umax_supply == 0.0125 && c.plant.supply_open_delay == 0.006);
  CHECK(c.plant.model.Kl == 6000.0 && c.plant.model.Ml == 21000.5);  // an integer is a number too
  CHECK(c.plant.friction.enabled && c.plant.friction.Fc == 180.0);
  CHECK(c.plant.flow == FlowModel::Ideal && base.flow == FlowModel::Orifice);  // the file's, not the preset's
  // What the file does not name stays the preset's.
  CHECK(c.plant.umax_exhaust == base.umax_exhaust && c.plant.model.Ll == base.model.Ll);
  CHECK(c.plant.exhaust_close_delay == base.exhaust_close_delay && c.plant.model.x1_max == base.model.x1_max);

  // The belief: the controller's model and IV's valve belief from the calibrated plant.
  ControllerParams cp = valveset_controller(2, ControllerType::Robust);
  apply_belief(cp, c.plant);
  CHECK(cp.model.Kl == 6000.0 && cp.model.Ml == 21000.5);
  CHECK(cp.robust.valves.umax_supply == 0.0125 && cp.robust.valves.umax_exhaust == base.umax_exhaust);
  CHECK(cp.robust.valves.supply_open_delay == 0.006 && !cp.robust.valves.orifice);
  CHECK(cp.robust.valves.dead_time == base.dead_time);
  CHECK(cp.robust.friction_init == 180.0);
  PlantParams frictionless = c.plant;
  frictionless.friction.enabled = false;
  apply_belief(cp, frictionless);
  CHECK(cp.robust.friction_init == 0.0);

  const auto err = [&](const std::string& name, const std::string& text) {
    return calibration_error(write_clutch(name, text));
  };
  CHECK(has(err("clutchctl_test_config_str.toml", head + "[plant.model]\nKl = \"6000\"\n"),
            "plant.model.Kl: expected a number, got"));
  CHECK(has(err("clutchctl_test_config_bool.toml", head + "[plant.friction]\nenabled = 1\n"),
            "plant.friction.enabled: expected true or false"));
  CHECK(has(err("clutchctl_test_config_int.toml", head + "[plant]\nsubsteps = 2.5\n"),
            "plant.substeps: expected a whole number"));
  CHECK(has(err("clutchctl_test_config_unknown.toml", head + "[plant]\numax_suply = 0.01\n"),
            "plant.umax_suply: not a PlantParams field"));
  CHECK(has(err("clutchctl_test_config_range.toml", head + "[plant.model]\nKl = -5.0\n"), "plant.model.Kl"));
  CHECK(has(err("clutchctl_test_config_none.toml", "[plant.model]\nKl = 5000.0\n"),
            "not a clutchctl calibration (no calibration.valveset"));
  CHECK(has(err("clutchctl_test_config_vs.toml", "[calibration]\nvalveset = 3\n"), "must be 1 or 2, got 3"));
  CHECK(has(err("clutchctl_test_config_base.toml", "[calibration]\nvalveset = 1\nbase = \"bus\"\n"),
            "calibration.base"));
  // No base: the truck.
  const CalibratedPlant t = load_calibrated_plant(write_clutch("clutchctl_test_config_nobase.toml",
                                                               "[calibration]\nvalveset = 1\n"));
  CHECK(t.valveset == 1 && t.plant.friction.enabled && t.plant.supply_tank.enabled);  // the truck's
  const CalibratedPlant off = load_calibrated_plant(write_clutch("clutchctl_test_config_off.toml",
      "[calibration]\nvalveset = 1\n[plant.friction]\nenabled = false\n"));
  CHECK(!off.plant.friction.enabled && off.plant.supply_tank.enabled);  // a bool from the file
}
