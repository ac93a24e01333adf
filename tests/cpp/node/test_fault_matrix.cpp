// The fault matrix of docs/SAFETY.md, measured: every in-process scenario runs the controller
// node (its default configuration: what clutchd runs) in closed loop against the plant node
// (the bench twin, clutch-plant's logic) with the fault injected where it happens: in the plant
// twin (PlantNodeConfig::faults: valves, supply, the sensor frames it sends) or at the
// controller node's inputs (the reference stream, bus events, loop timing). For each scenario
// it measures the detection time in ticks, checks the safe state's action and measures the
// recovery, asserts the row's bound, and compares the table it builds with docs/SAFETY.md
// (CLUTCHCTL_WRITE_FAULT_MATRIX=1 rewrites that table instead).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "can/secoc.hpp"
#include "check.hpp"
#include "node_helpers.hpp"
#include "test_mac.hpp"
#include "plant/truck.hpp"

using namespace helpers;
namespace fault = can::fault;

namespace {

constexpr int kOnset = 800;      // tick of the onset (the loop has settled at the first target)
constexpr int kDuration = 300;   // ticks the fault lasts
constexpr int kAfter = 1200;     // ticks after it, for the recovery (the overrun escalation clears when
                                 // its 1000-tick window holds fewer than 200: ~800 ms after the fault)
constexpr int kNone = -1;        // "not detected": no trip within the fault's 300 ticks

// Where a fault is injected on the controller's side of the bus.
// Kill: the controller node stops at the onset (SIGKILL: not even the shutdown frame) and a new
// one starts at the end of the fault (the restart).
enum class NodeFault { None, ReferenceLoss, TxFailure, BusOff, Overrun, Kill };

struct Scenario {
  const char* name;
  const char* injected;       // how, for the table
  PlantFaultKind plant_kind;  // the twin's fault (used when `in_plant`)
  bool in_plant;
  double value;               // its parameter, SI (NaN: the kind's default)
  NodeFault node;
  double ref_before, ref_after;  // [m] the reference before and from the onset
  std::uint16_t bits;         // the fault bits that must name it (when detected)
  // The bound asserted on the worst detection time [ticks]; kNone: must NOT be detected (today's
  // behaviour, measured; when a monitor that catches it lands, the row gets the bound it
  // achieves).
  int bound;
  const char* note;           // the action and recovery said in words, for the table
  SafeState safe_state = SafeState::Hold;  // clutchd's default unless the row says otherwise
  bool secoc = false;         // every node and the TCU authenticate their frames (test_mac.hpp:
                              // the nodes' handling is measured here, CMAC-AES-128 in test_secoc)
};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using K = PlantFaultKind;

// The matrix. Plant faults start at the onset and last kDuration ticks; the reference steps at
// the onset so that the valves must move air (a reading that freezes while the valves stay
// closed contradicts nothing: docs/SAFETY.md, "What they cannot see").
const Scenario kScenarios[] = {
    {"sensor stops sending", "twin: `sensor-silent`", K::SensorSilent, true, kNaN, NodeFault::None, 2e-3, 12e-3,
     fault::kSensorTimeout, 7, "hold; auto after 10 good frames"},
    {"position frozen", "twin: `position-frozen`", K::PositionFrozen, true, kNaN, NodeFault::None, 2e-3, 12e-3,
     fault::kPositionStuck | fault::kModelInconsistent, 20, "hold; latched until enable 0 → 1"},
    {"pressure frozen", "twin: `pressure-frozen`", K::PressureFrozen, true, kNaN, NodeFault::None, 2e-3, 12e-3,
     fault::kPressureStuck | fault::kModelInconsistent, 20, "hold; latched until enable 0 → 1"},
    {"position jumps (uniform 0..25 mm each frame)", "twin: `position-jump`", K::PositionJump, true, kNaN,
     NodeFault::None, 2e-3, 12e-3, fault::kPositionRate, 20, "hold; latched until enable 0 → 1"},
    {"pressure jumps (uniform P0..PS each frame)", "twin: `pressure-jump`", K::PressureJump, true, kNaN,
     NodeFault::None, 2e-3, 12e-3, fault::kPressureRate, 20, "hold; latched until enable 0 → 1"},
    {"position offset +5 mm (a step)", "twin: `position-offset:5`", K::PositionOffset, true, 5e-3, NodeFault::None,
     5e-3, 5e-3, fault::kPositionRate, 20, "hold; latched until enable 0 → 1"},
    {"position offset +1 mm (a step)", "twin: `position-offset:1`", K::PositionOffset, true, 1e-3, NodeFault::None,
     5e-3, 5e-3, fault::kPositionRate | fault::kPositionStuck | fault::kModelInconsistent, 20,
     "hold; latched until enable 0 → 1"},
    {"position offset +0.2 mm (a step)", "twin: `position-offset:0.2`", K::PositionOffset, true, 0.2e-3,
     NodeFault::None, 5e-3, 5e-3, fault::kPositionRate | fault::kPositionStuck | fault::kModelInconsistent, kNone,
     "not detectable by plausibility (inside the rate bounds, consistent afterwards): the loop holds 0.2 mm off"},
    {"pressure offset +1 bar (a step)", "twin: `pressure-offset:1`", K::PressureOffset, true, 1e5, NodeFault::None,
     5e-3, 5e-3, fault::kPressureRate, 20, "hold; latched until enable 0 → 1"},
    {"pressure offset +0.1 bar (a step)", "twin: `pressure-offset:0.1`", K::PressureOffset, true, 0.1e5,
     NodeFault::None, 5e-3, 5e-3, fault::kPressureRate | fault::kPositionStuck | fault::kModelInconsistent, 20,
     "hold (a still piston cannot hold the extra force); latched until enable 0 → 1"},
    {"pressure offset +0.02 bar (a step)", "twin: `pressure-offset:0.02`", K::PressureOffset, true, 0.02e5,
     NodeFault::None, 5e-3, 5e-3, fault::kPressureRate | fault::kPositionStuck | fault::kModelInconsistent, kNone,
     "not detectable: inside the reading's band (2500 Pa); the position loop is unaffected"},
    {"position noise burst (σ 1 mm)", "twin: `position-noise:1`", K::PositionNoise, true, 1e-3, NodeFault::None,
     5e-3, 5e-3, fault::kPositionRate, 20, "hold; latched until enable 0 → 1"},
    {"pressure noise burst (σ 0.3 bar)", "twin: `pressure-noise:0.3`", K::PressureNoise, true, 0.3e5,
     NodeFault::None, 5e-3, 5e-3, fault::kPressureRate, 20, "hold; latched until enable 0 → 1"},
    {"forged sender (counter + 1, reading frozen)", "twin: `forged-sender`", K::ForgedSender, true,
     kNaN, NodeFault::None, 2e-3, 12e-3,
     fault::kSensorE2E | fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold (the E2E two-sender monitor: genuine frames repeat the forger's counter with other content); "
     "latched until enable 0 → 1"},
    {"CRC errors 10 % (every 10th frame)", "twin: `crc:0.1`", K::CrcError, true, 0.1,
     NodeFault::None, 2e-3, 12e-3, fault::kSensorE2E, kNone,
     "not detected: each bad frame is a stale tick (last command held once); the loop tracks"},
    {"CRC errors 50 % (every other frame)", "twin: `crc:0.5`", K::CrcError, true, 0.5,
     NodeFault::None, 2e-3, 12e-3, fault::kSensorE2E, 20,
     "hold (the E2E window: more than 2 bad frames in 20); auto once the window is valid again"},
    {"CRC errors 100 %", "twin: `crc`", K::CrcError, true, kNaN, NodeFault::None, 2e-3, 12e-3,
     fault::kSensorE2E, 2, "hold; auto when the E2E window is valid again (18 good of 20)"},
    {"counter errors 50 % (every other frame repeated)", "twin: `counter:0.5`", K::CounterError,
     true, 0.5, NodeFault::None, 2e-3, 12e-3, fault::kSensorE2E, 20,
     "hold (the E2E window: more than 2 bad frames in 20); auto once the window is valid again"},
    {"counter errors 100 % (counter frozen)", "twin: `counter`", K::CounterError, true, kNaN, NodeFault::None,
     2e-3, 12e-3, fault::kSensorE2E, 2, "hold; auto when the E2E window is valid again (18 good of 20)"},
    {"reference lost (TCU silent)", "node: no reference frame", K::SensorSilent, false, kNaN,
     NodeFault::ReferenceLoss, 2e-3, 2e-3, fault::kReferenceTimeout, 52, "hold; auto at the next reference"},
    {"TX failure (valve command not queued)", "node: `TxFailed` every tick", K::SensorSilent, false, kNaN,
     NodeFault::TxFailure, 2e-3, 12e-3, fault::kTxFailed, 1, "hold; auto after a send succeeds"},
    {"bus-off", "node: `BusOff`, `Restarted` at the end", K::SensorSilent, false, kNaN, NodeFault::BusOff, 2e-3,
     12e-3, fault::kCanBusOff, 1, "hold; auto after `Restarted`"},
    {"persistent overrun (every period)", "node: overrun every tick", K::SensorSilent,
     false, kNaN, NodeFault::Overrun, 2e-3, 12e-3, fault::kOverrun, 200,
     "every tick a gap tick (valves closed); escalation (200 overrun ticks in 1000) trips to hold"},
    {"clutchd killed (SIGKILL) 20 ms into a stroke, restarted 300 ms later", "node: no frames, then a new node",
     K::SensorSilent, false, kNaN, NodeFault::Kill, 2e-3, 12e-3, 0, 6,
     "the valve driver's 5 ms command timeout closes both valves; the new node starts safe and recovers"},
    {"supply pressure lost (line vented)", "twin: `supply-loss`", K::SupplyLoss, true, kNaN, NodeFault::None, 2e-3,
     12e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold (nothing left to supply); latched until enable 0 → 1"},
    {"supply pressure drops to 7 bar", "twin: `supply-loss:7`", K::SupplyLoss, true, 7e5, NodeFault::None, 2e-3,
     12e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, kNone,
     "not a fault: above the 0.6 PS the monitors rely on; the loop tracks (slower strokes)"},
    {"supply pressure drops to 3 bar", "twin: `supply-loss:3`", K::SupplyLoss, true, 3e5, NodeFault::None, 2e-3,
     12e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold (below the 0.6 PS relied on, the stroke cannot be completed); latched until enable 0 → 1"},
    {"supply valve stuck open", "twin: `supply-stuck-open`", K::SupplyStuckOpen, true, kNaN, NodeFault::None, 5e-3,
     5e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold cannot stop it: the piston strokes to the stop (disengages); for `exhaust` see the next row"},
    {"supply valve stuck open, `safe_state = exhaust`", "twin: `supply-stuck-open`", K::SupplyStuckOpen, true,
     kNaN, NodeFault::None, 5e-3, 5e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent,
     20, "exhaust vents against the stuck supply: equal ideal valves (paper) hold the piston, the truck's do not",
     SafeState::Exhaust},
    {"supply valve stuck closed", "twin: `supply-stuck-closed`", K::SupplyStuckClosed, true, kNaN, NodeFault::None,
     2e-3, 12e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold; latched until enable 0 → 1"},
    {"exhaust valve stuck open", "twin: `exhaust-stuck-open`", K::ExhaustStuckOpen, true, kNaN, NodeFault::None,
     8e-3, 8e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold cannot stop it: the chamber vents, the clutch engages"},
    {"exhaust valve stuck closed", "twin: `exhaust-stuck-closed`", K::ExhaustStuckClosed, true, kNaN,
     NodeFault::None, 12e-3, 2e-3, fault::kPositionStuck | fault::kPressureStuck | fault::kModelInconsistent, 20,
     "hold; latched until enable 0 → 1"},
    {"SecOC: forged sender without the key (counter + 1, a wrong MAC)", "twin: `forged-sender`, both `--secoc-key`",
     K::ForgedSender, true, kNaN, NodeFault::None, 2e-3, 12e-3, fault::kSensorE2E, 20,
     "hold (SecOC refuses each forged frame, an error in the E2E window; never two-sender evidence); auto once "
     "the window is valid again", SafeState::Hold, true},
};

// One run's measurements.
struct Measured {
  int detect = kNone;        // ticks from the onset to the first safe tick naming the fault
  std::uint16_t bits = 0;    // the scenario's bits active then
  bool hold_ok = true;       // every safe tick sent both valves closed
  int recover = kNone;       // ticks from the end of the fault (or the TCU's enable = 1) to acting
  bool acked = false;        // recovery needed the TCU's enable 0 -> 1 (a latched fault)
  double moved_mm = 0.0;     // piston travel from the detection to the end of the fault [mm]
  bool tripped_during = false;  // any trip in the fault window (for the kNone rows)
  int trip_tick = kNone;
  std::uint16_t trip_bits = 0;
};

Measured run(const Scenario& sc, PlantPreset preset) {
  PlantNodeConfig pc;
  pc.plant = valveset_plant(1, preset);
  pc.plant.x1_noise = 5e-6;  // the evaluation's noise (python/harness/clutchctl/evaluate.py)
  pc.plant.p_noise = 200.0;
  pc.plant.seed = 7;
  if (sc.in_plant) {
    PlantFault f;
    f.kind = sc.plant_kind;
    f.start = double(kOnset - 1) * pc.plant.period;  // in force from step kOnset on (plant time before it)
    f.duration = double(kDuration) * pc.plant.period - 1e-9;
    f.value = sc.value;
    pc.faults.push_back(f);
  }
  // clutchd's defaults: rationality on, hold, auto recovery.
  ControllerNodeConfig cc = default_config(1);
  cc.safe_state = sc.safe_state;
  TestMac mac;
  auto make_node = [&] { return sc.secoc ? new ControllerNode(cc, mac, 1000, 0) : new ControllerNode(cc); };
  std::unique_ptr<ControllerNode> node(make_node());
  PlantNode plant = sc.secoc ? PlantNode(pc, mac, 1, 0) : PlantNode(pc);
  Sender tcu;
  can::secoc::Sender tcu_auth(1);
  TxFrame auth;
  auth.dlc = can::secoc::kAuthDlc;
  Measured m;
  std::uint64_t overruns = 0;
  int ack_from = -1;  // tick of the TCU's first enable = 0 after a latched trip
  double x_detect = 0.0;
  // A killed controller's last command is the supply opening 20 ms into the step.
  const int step_at = sc.node == NodeFault::Kill ? kOnset - 20 : kOnset;
  const int end = kOnset + kDuration;
  for (int k = 0; k < end + kAfter; ++k) {
    const std::int64_t now = std::int64_t(k) * kMs;
    const bool during = k >= kOnset && k < end;
    const double ref = k < step_at ? sc.ref_before : sc.ref_after;
    if (sc.node == NodeFault::Kill && k == end) node.reset(make_node());
    ControllerNode& ctrl = *node;
    const bool killed = during && sc.node == NodeFault::Kill;
    // In bus-off the controller neither sends nor receives; killed, it does nothing at all.
    const bool deaf = during && (sc.node == NodeFault::BusOff || killed);
    if (during && sc.node == NodeFault::Overrun) ctrl.on_timing(2 * kMs, ++overruns);
    const std::uint64_t stale_before = plant.stats().stale_periods;
    const TxFrame s = plant.tick(now, k == 0 ? 0 : 1);
    if (killed) {  // detection: the plant twin's valve driver drops the last command
      if (m.detect == kNone && plant.stats().stale_periods > stale_before) {
        m.detect = k - kOnset;
        x_detect = plant.plant().state()(0);
      }
      if (m.detect != kNone) m.moved_mm = std::fabs(plant.plant().state()(0) - x_detect) * 1e3;
      continue;
    }
    if (plant.sensor_sent() && !deaf) feed(ctrl, s, now);
    if (plant.take_auth(auth) && !deaf) feed(ctrl, auth, now);  // SecOC rows: right behind it
    TxFrame forged;
    if (plant.forged_frame(forged) && !deaf) feed(ctrl, forged, now);
    if (plant.forged_auth(auth) && !deaf) feed(ctrl, auth, now);
    // The TCU: a reference every 10 ms; after a latched trip, once the fault is over, enable = 0
    // for 20 ms, then enable = 1 again (its acknowledgement).
    const bool ref_lost = during && sc.node == NodeFault::ReferenceLoss;
    bool enable = true;
    if (m.acked && k >= end && k < end + 20) enable = false;
    if (m.acked && ack_from < 0 && k == end) ack_from = k;
    if (k % 10 == 0 && !ref_lost && !deaf) {
      const TxFrame r = tcu.reference(ref, enable);
      feed(ctrl, r, now);
      auth.id = can::secoc::kReferenceAuthId;
      if (sc.secoc && tcu_auth.sign(mac, can::kReferenceDataId, r.data, r.dlc, auth.data)) feed(ctrl, auth, now);
    }
    if (sc.node == NodeFault::BusOff && k == kOnset) ctrl.on_bus_event(BusEvent::BusOff);
    if (sc.node == NodeFault::BusOff && k == end) ctrl.on_bus_event(BusEvent::Restarted);
    const ControllerTick t = ctrl.tick(now);
    // The valve command goes out, and the port reports the write's result.
    if (sc.node == NodeFault::TxFailure && during) ctrl.on_bus_event(BusEvent::TxFailed);
    else if (!deaf) {
      plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
      if (t.has_valve_auth) plant.on_frame(t.valve_auth.id, t.valve_auth.data, t.valve_auth.dlc, now);
    }
    if (sc.node == NodeFault::TxFailure && !during) ctrl.on_bus_event(BusEvent::TxOk);
    if (k < kOnset) continue;
    // Hold: both closed; exhaust: never the supply.
    if (t.safe && (t.cmd.supply || (t.cmd.exhaust && sc.safe_state == SafeState::Hold))) m.hold_ok = false;
    if (during && t.safe && !m.tripped_during) m.tripped_during = true, m.trip_tick = k - kOnset, m.trip_bits = t.active;
    if (during && m.detect == kNone && t.safe && (t.active & sc.bits)) {
      m.detect = k - kOnset;
      m.bits = t.active & sc.bits;
      m.acked = (t.active & kRationalityFaults) != 0;
      x_detect = plant.plant().state()(0);
    }
    if (during && m.detect != kNone) m.moved_mm = std::fabs(plant.plant().state()(0) - x_detect) * 1e3;
    const int from = m.acked ? ack_from : end;
    if (m.detect != kNone && m.recover == kNone && from >= 0 && k >= from && !t.safe) m.recover = k - from;
  }
  // SecOC rows: the forger's frames were refused before the E2E checks, so never evidence of a
  // second sender (the E2E window's errors tripped), and every genuine frame was authenticated.
  if (sc.secoc) {
    CHECK(node->stats().sender_conflicts == 0);
    CHECK(node->stats().secoc_bad_mac > 0 && node->stats().secoc_replayed == 0 && node->stats().secoc_unpaired == 0);
    CHECK(plant.stats().secoc_refused == 0);
  }
  return m;
}

// Bit names for the table.
std::string bit_names(std::uint16_t bits) {
  std::string s;
  for (const auto& b : can::fault::kBits)
    if (bits & (1u << b.bit)) s += std::string(s.empty() ? "" : ", ") + b.name;
  return s.empty() ? "—" : s;
}

std::string table(const std::vector<std::string>& rows) {
  std::string t =
      "| # | Scenario | Injected | Detected by | Detection [ticks = ms] | Bound asserted | Safe state and "
      "recovery | Piston travel after the trip, paper / truck [mm] | Recovery [ticks] |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const std::string& r : rows) t += r;
  return t;
}

const char* kBegin = "<!-- fault-matrix:begin (tests/cpp/node/test_fault_matrix.cpp writes this table) -->\n";
const char* kEnd = "<!-- fault-matrix:end -->";

}  // namespace

TEST_CASE("fault matrix: every scenario detected within its bound (or, where stated, not), hold "
          "sends both closed, recovery measured; docs/SAFETY.md carries these numbers") {
  const PlantPreset presets[] = {PlantPreset::Paper, PlantPreset::Truck};
  std::vector<std::string> rows;
  int n = 0;
  for (const Scenario& sc : kScenarios) {
    ++n;
    int worst = 0, worst_rec = 0;
    bool any_missed = false, any_tripped = false, acked = false;
    std::uint16_t bits = 0;
    double moved[2] = {0.0, 0.0};
    int np = 0;
    for (const PlantPreset pr : presets) {
      const Measured m = run(sc, pr);
      if (m.detect == kNone) any_missed = true;
      else worst = std::max(worst, m.detect);
      any_tripped |= m.tripped_during;
      bits |= m.bits;
      acked |= m.acked;
      moved[np++] = m.moved_mm;
      worst_rec = std::max(worst_rec, m.recover);
      CHECK(m.hold_ok);
      if (sc.bound != kNone) {
        if (m.detect == kNone || m.detect > sc.bound)
          std::printf("  %s, plant %d: detection %d ticks (bound %d), bits 0x%04x\n", sc.name,
                      static_cast<int>(pr), m.detect, sc.bound, m.bits);
        CHECK(m.detect != kNone);
        CHECK(m.detect <= sc.bound);
        if (m.recover == kNone) std::printf("  %s, plant %d: no recovery\n", sc.name, static_cast<int>(pr));
        CHECK(m.recover != kNone);  // and it acts again afterwards
      } else {
        if (m.tripped_during)
          std::printf("  %s, plant %d: tripped after %d ticks, bits 0x%04x (stated: not detected)\n", sc.name,
                      static_cast<int>(pr), m.detect, m.bits);
        CHECK(!m.tripped_during);  // today's behaviour: change the row's bound when that changes
      }
    }
    const bool detected = !any_missed;
    char travel[32] = "—";
    if (detected) std::snprintf(travel, sizeof travel, "%.1f / %.1f", moved[0], moved[1]);
    const std::string cells[] = {
        std::to_string(n), sc.name, sc.injected,
        detected ? (sc.bits ? bit_names(bits) : "the valve driver's command timeout") : "—",
        detected ? std::to_string(worst) : any_tripped ? "partly" : "not detected",
        sc.bound == kNone ? "no trip" : "≤ " + std::to_string(sc.bound), sc.note, travel,
        detected ? std::to_string(worst_rec) + (acked ? " after enable = 0" : " after the fault") : "—"};
    std::string row = "|";
    for (const std::string& c : cells) row += " " + c + " |";
    rows.push_back(row + "\n");
  }
  const std::string t = table(rows);
  std::printf("%s", t.c_str());
  const std::string path = std::string(CLUTCHCTL_SOURCE_DIR) + "/docs/SAFETY.md";
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string doc = ss.str();
  const std::size_t a = doc.find(kBegin), e = doc.find(kEnd);
  CHECK(a != std::string::npos && e != std::string::npos && a < e);
  if (a == std::string::npos || e == std::string::npos) return;
  const std::size_t body = a + std::string(kBegin).size();
  if (std::getenv("CLUTCHCTL_WRITE_FAULT_MATRIX") != nullptr) {
    doc.replace(body, e - body, t);
    std::ofstream(path) << doc;
    std::printf("  docs/SAFETY.md: fault matrix written\n");
  } else {
    if (doc.compare(body, e - body, t) != 0)
      std::printf("  docs/SAFETY.md's fault matrix is stale: CLUTCHCTL_WRITE_FAULT_MATRIX=1 %s\n",
                  "build/cpp/cpp/node/test_fault_matrix");
    CHECK(doc.compare(body, e - body, t) == 0);
  }
  CHECK(n >= 25);
}

TEST_MAIN()
