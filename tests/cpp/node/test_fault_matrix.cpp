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
// RefForger100 / RefForger10: a second sender on the reference ID (counter = the genuine one + 1,
// target 20 mm) every 100 / 10 ms. Replay: the controller node restarts at the onset and frames
// recorded 0.5 s earlier (sensor and reference, with their SecOC frames on a SecOC row) are
// sent again, each tick before the genuine ones. BusOffCycles: bus-off every 20 ms, restarted
// 10 ms later; TxFailSome: one failed send in 12; ErrorPassiveCycles: error passive every 50 ms.
enum class NodeFault {
  None, ReferenceLoss, TxFailure, BusOff, Overrun, Kill,
  RefForger100, RefForger10, Replay, BusOffCycles, TxFailSome, ErrorPassiveCycles
};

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
  int duration = kDuration;   // ticks the fault lasts
  std::uint8_t escalation = 0;  // escalation bits that must hold at the detection (0: none asked)
  // > 0: asserted bound on the real piston's distance from the genuine target during the fault
  // [mm] (the 2 mm for the faults that could move it).
  double max_off_mm = 0.0;
  bool never_acts = false;    // the node must not act at any tick of the fault (the replay rows)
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
    // Issue 22, round 2: slow drift, tracking, a second sender on the reference, replay into a
    // restarted node, bus trouble. The drift rows' bounds are the slow-drift monitor's own
    // (docs/SAFETY.md, "Tracking and slow drift"): its threshold, 2 readings' bands of p V(x1) at
    // 5 mm (2 x 0.72 J), over the rate the drift gives p V(x1) (p A v at the static 4.0 bar:
    // 4.9 J/s at 1 mm/s), plus the closing pipeline (10 ticks): 303 and 2940 ticks. The pressure
    // ramps' are measured (the tracking path's time depends on when the error leaves 1 mm).
    {"position reading drifts +1 mm/s, at rest at 5 mm", "twin: `position-drift:1` for 10 s",
     K::PositionDrift, true, 1e-3, NodeFault::None, 5e-3, 5e-3, fault::kModelInconsistent, 303,
     "hold (slow drift: p V(x1) moves with both valves closed); latched until enable 0 → 1", SafeState::Hold,
     false, 10000, 0, 2.0},
    {"position reading drifts −1 mm/s, at rest at 5 mm", "twin: `position-drift:-1` for 10 s",
     K::PositionDrift, true, -1e-3, NodeFault::None, 5e-3, 5e-3, fault::kModelInconsistent, 303,
     "hold (slow drift); latched until enable 0 → 1", SafeState::Hold, false, 10000, 0, 2.0},
    {"position reading drifts +0.1 mm/s, at rest at 5 mm", "twin: `position-drift:0.1` for 10 s",
     K::PositionDrift, true, 0.1e-3, NodeFault::None, 5e-3, 5e-3, fault::kModelInconsistent, 2940,
     "hold (slow drift); latched until enable 0 → 1", SafeState::Hold, false, 10000, 0, 2.0},
    {"pressure reading ramps +0.03 bar/s, step 3 → 12 mm", "twin: `pressure-drift:0.03` for 20 s",
     K::PressureDrift, true, 0.03e5, NodeFault::None, 3e-3, 12e-3, fault::kModelInconsistent, 20000,
     "hold (slow drift on the paper plant, tracking on the truck: 1 mm off while commanded towards the target "
     "for longer than the stroke needs); latched until enable 0 → 1", SafeState::Hold, false, 20000, 0, 2.0},
    // The truck's stiction keeps the valves pulsing (no closed stretch for the slow-drift
    // monitor) while the piston sinks away from its target: the tracking monitor's creep rule
    // trips (before it, the stroke limit alone tripped with the piston 5.19 mm off).
    {"pressure reading ramps +0.3 bar/s, step 3 → 12 mm", "twin: `pressure-drift:0.3` for 10 s",
     K::PressureDrift, true, 0.3e5, NodeFault::None, 3e-3, 12e-3, fault::kModelInconsistent, 2500,
     "hold (slow drift on the paper plant; on the truck the tracking monitor's creep rule: the piston moves away "
     "from its target while the valves pulse); latched until enable 0 → 1",
     SafeState::Hold, false, 10000, 0, 2.0},
    {"second sender on the reference (counter + 1, 20 mm) every 100 ms, no SecOC",
     "node: a forged reference 5 ms after a genuine one", K::SensorSilent, false, kNaN, NodeFault::RefForger100,
     5e-3, 5e-3, fault::kReferenceE2E, 20,
     "hold at the first counter collision (the genuine frame repeats the forger's counter with other content: "
     "sender_limit 1); auto once the sender window is clear", SafeState::Hold, false, kDuration,
     can::escalation::kReferenceSenders, 2.0},
    {"second sender on the reference (counter + 1, 20 mm) every 10 ms, no SecOC",
     "node: a forged reference 5 ms after each genuine one", K::SensorSilent, false, kNaN, NodeFault::RefForger10,
     5e-3, 5e-3, fault::kReferenceE2E, 20, "hold at the first counter collision; auto once the sender window is clear",
     SafeState::Hold, false, kDuration, can::escalation::kReferenceSenders, 2.0},
    {"replay into a restarted node (frames recorded 0.5 s earlier at 12 mm, target now 2 mm), no SecOC",
     "node: restarted at the onset, the recording sent before the genuine frames", K::SensorSilent, false, kNaN,
     NodeFault::Replay, 12e-3, 2e-3, fault::kSensorE2E | fault::kReferenceE2E, 20,
     "never acts: the restarted node starts safe and the recording's counters collide with the genuine "
     "stream's (two-sender evidence); auto after the replay. Not caught without a genuine stream beside it",
     SafeState::Hold, false, kDuration, 0, 0.0, true},
    {"replay into a restarted node, SecOC", "as above, the recorded authentication frames too", K::SensorSilent,
     false, kNaN, NodeFault::Replay, 12e-3, 2e-3, fault::kSensorE2E | fault::kReferenceE2E, 20,
     "never acts: the first genuine frame moves the freshness past the recording, every replayed pair after it "
     "is refused (`replayed`, an E2E error); auto after the replay", SafeState::Hold, true, kDuration, 0, 0.0, true},
    {"bus-off every 20 ms (restarted 10 ms later)", "node: `BusOff`, `Restarted` 10 ticks later, repeated",
     K::SensorSilent, false, kNaN, NodeFault::BusOffCycles, 2e-3, 12e-3, fault::kCanBusOff, 81,
     "hold at each bus-off; the 5th bus event in 1000 ticks latches (BusTrouble) until enable 0 → 1",
     SafeState::Hold, false, kDuration, can::escalation::kBusTrouble},
    {"TX failure 1 tick in 12", "node: `TxFailed` every 12th tick", K::SensorSilent, false, kNaN,
     NodeFault::TxFailSome, 2e-3, 12e-3, fault::kCanBusOff, 49,
     "hold at each failure; the 5th in 1000 ticks latches (BusTrouble) until enable 0 → 1", SafeState::Hold, false,
     kDuration, can::escalation::kBusTrouble},
    {"error passive every 50 ms", "node: `ErrorPassive` every 50 ticks", K::SensorSilent, false, kNaN,
     NodeFault::ErrorPassiveCycles, 2e-3, 12e-3, fault::kCanBusOff, 201,
     "a warning each time; the 5th in 1000 ticks latches (BusTrouble) until enable 0 → 1", SafeState::Hold, false,
     kDuration, can::escalation::kBusTrouble},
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
  double max_off_mm = 0.0;   // the real piston's largest distance from the genuine target in the fault [mm]
  double off_at_trip_mm = -1.0;  // ... at the detection (-1: not detected)
  bool acted_during = false;  // the node acted (not safe) at a tick of the fault
  std::uint64_t tracking_trips = 0, drift_trips = 0;  // which long-horizon monitor set ModelInconsistent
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
    f.duration = double(sc.duration) * pc.plant.period - 1e-9;
    f.value = sc.value;
    pc.faults.push_back(f);
  }
  // clutchd's defaults: rationality on, hold, auto recovery.
  ControllerNodeConfig cc = default_config(1);
  cc.safe_state = sc.safe_state;
  TestMac mac;
  // A restarted node's valve freshness starts at its wall clock in ms (docs/SAFETY.md,
  // "Freshness"): here 1000 + the tick it starts at, above every value its predecessor sent.
  int started_at = 0;
  auto make_node = [&] {
    return sc.secoc ? new ControllerNode(cc, mac, 1000 + static_cast<std::uint64_t>(started_at), 0)
                    : new ControllerNode(cc);
  };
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
  const int end = kOnset + sc.duration;
  // The replay rows: what the bus carried 0.5 s before the onset, per tick, sent again.
  constexpr int kRecordFrom = kOnset - 500;
  std::vector<std::vector<TxFrame>> recorded(kDuration);
  auto record = [&](int k, const TxFrame& f) {
    if (sc.node == NodeFault::Replay && k >= kRecordFrom && k < kRecordFrom + kDuration)
      recorded[static_cast<std::size_t>(k - kRecordFrom)].push_back(f);
  };
  TxFrame last_ref;  // the TCU's latest reference frame (the forger numbers after it)
  bool settled = false;  // the real piston reached the target (or 300 ms have passed) since the onset
  for (int k = 0; k < end + kAfter; ++k) {
    const std::int64_t now = std::int64_t(k) * kMs;
    const bool during = k >= kOnset && k < end;
    const double ref = k < step_at ? sc.ref_before : sc.ref_after;
    if (sc.node == NodeFault::Kill && k == end) started_at = k, node.reset(make_node());
    if (sc.node == NodeFault::Replay && k == kOnset) started_at = k, node.reset(make_node());  // clutchd restarted
    ControllerNode& ctrl = *node;
    if (during && sc.node == NodeFault::Replay)
      for (const TxFrame& f : recorded[static_cast<std::size_t>(k - kOnset)]) feed(ctrl, f, now);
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
    if (plant.sensor_sent() && !deaf) feed(ctrl, s, now), record(k, s);
    if (plant.take_auth(auth) && !deaf) feed(ctrl, auth, now), record(k, auth);  // SecOC rows: right behind it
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
      record(k, r);
      last_ref = r;
      auth.id = can::secoc::kReferenceAuthId;
      if (sc.secoc && tcu_auth.sign(mac, can::kReferenceDataId, r.data, r.dlc, auth.data))
        feed(ctrl, auth, now), record(k, auth);
    }
    // The second sender on the reference: 5 ms after a genuine frame, numbered after it.
    const int forger_period = sc.node == NodeFault::RefForger100 ? 100 : sc.node == NodeFault::RefForger10 ? 10 : 0;
    if (during && forger_period > 0 && (k - kOnset) % forger_period == 5) {
      can::ReferenceFrame genuine{};
      can::decode(last_ref.data, last_ref.dlc, genuine);
      TxFrame forged_ref;
      forged_ref.id = can::kReferenceId;
      can::encode(can::ReferenceFrame{20e-3, true, can::TypeCode::Unspecified, can::next_counter(genuine.counter)},
                  forged_ref.data);
      feed(ctrl, forged_ref, now);
    }
    const int in_fault = k - kOnset;
    if (during && sc.node == NodeFault::BusOffCycles && in_fault % 20 == 0) ctrl.on_bus_event(BusEvent::BusOff);
    if (during && sc.node == NodeFault::BusOffCycles && in_fault % 20 == 10) ctrl.on_bus_event(BusEvent::Restarted);
    if (during && sc.node == NodeFault::ErrorPassiveCycles && in_fault % 50 == 0)
      ctrl.on_bus_event(BusEvent::ErrorPassive);
    if (sc.node == NodeFault::BusOff && k == kOnset) ctrl.on_bus_event(BusEvent::BusOff);
    if (sc.node == NodeFault::BusOff && k == end) ctrl.on_bus_event(BusEvent::Restarted);
    const ControllerTick t = ctrl.tick(now);
    // The valve command goes out, and the port reports the write's result.
    if ((sc.node == NodeFault::TxFailure || (sc.node == NodeFault::TxFailSome && in_fault % 12 == 0)) && during)
      ctrl.on_bus_event(BusEvent::TxFailed);
    else if (!deaf) {
      plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, now);
      if (t.has_valve_auth) plant.on_frame(t.valve_auth.id, t.valve_auth.data, t.valve_auth.dlc, now);
    }
    if ((sc.node == NodeFault::TxFailure && !during) ||
        (sc.node == NodeFault::TxFailSome && !(during && in_fault % 12 == 0)))
      ctrl.on_bus_event(BusEvent::TxOk);
    if (k < kOnset) continue;
    // Hold: both closed; exhaust: never the supply.
    if (t.safe && (t.cmd.supply || (t.cmd.exhaust && sc.safe_state == SafeState::Hold))) m.hold_ok = false;
    if (during && t.safe && !m.tripped_during) m.tripped_during = true, m.trip_tick = k - kOnset, m.trip_bits = t.active;
    if (during && !t.safe) m.acted_during = true;
    // Off the genuine target once the piston has reached it (a step's own stroke is no fault).
    const double off_mm = std::fabs(plant.plant().state()(0) - sc.ref_after) * 1e3;
    if (during && (off_mm < 0.5 || k >= kOnset + 300)) settled = true;  // or 300 ms on: where it should be
    if (during && settled) m.max_off_mm = std::max(m.max_off_mm, off_mm);
    const std::uint8_t esc = ctrl.supervisor_state().escalation;
    // What the TCU reads: the supervisor frame carries the latch (bit 7 of SUP_Escalation).
    if (t.has_status && (esc & can::escalation::kBusTrouble)) {
      can::SupervisorFrame sup{};
      CHECK(can::decode(t.supervisor.data, t.supervisor.dlc, sup) == can::DecodeStatus::Ok);
      CHECK((sup.escalation & can::escalation::kBusTrouble) != 0);
    }
    if (during && m.detect == kNone && t.safe && (t.active & sc.bits) && (esc & sc.escalation) == sc.escalation) {
      m.detect = k - kOnset;
      m.bits = t.active & sc.bits;
      m.acked = (t.active & kRationalityFaults) != 0 || (esc & can::escalation::kBusTrouble) != 0;
      x_detect = plant.plant().state()(0);
      m.off_at_trip_mm = off_mm;
    }
    if (during && m.detect != kNone) m.moved_mm = std::fabs(plant.plant().state()(0) - x_detect) * 1e3;
    const int from = m.acked ? ack_from : end;
    if (m.detect != kNone && m.recover == kNone && from >= 0 && k >= from && !t.safe) m.recover = k - from;
  }
  // SecOC rows: the forger's frames were refused before the E2E checks, so never evidence of a
  // second sender (the E2E window's errors tripped), and every genuine frame was authenticated.
  if (sc.secoc && sc.node == NodeFault::Replay) {
    // The recording was refused as replayed, never taken as two-sender evidence.
    CHECK(node->stats().sender_conflicts == 0);
    CHECK(node->stats().secoc_replayed > 0 && node->stats().secoc_bad_mac == 0);
    CHECK(plant.stats().secoc_refused == 0);
  } else if (sc.secoc) {
    CHECK(node->stats().sender_conflicts == 0);
    CHECK(node->stats().secoc_bad_mac > 0 && node->stats().secoc_replayed == 0 && node->stats().secoc_unpaired == 0);
    CHECK(plant.stats().secoc_refused == 0);
  }
  m.tracking_trips = node->stats().tracking_trips;
  m.drift_trips = node->stats().drift_trips;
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
      "recovery | Piston travel after the trip, paper / truck [mm] | Real piston off its genuine target in the "
      "fault, worst [mm] | Recovery [ticks] |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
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
    double worst_off = 0.0;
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
      worst_off = std::max(worst_off, m.max_off_mm);
      if (sc.bits == fault::kModelInconsistent)
        std::printf("  %s, plant %d: detection %d ticks, tracking trips %llu, drift trips %llu, off %.2f mm "
                    "(at the trip %.2f mm)\n",
                    sc.name, static_cast<int>(pr), m.detect, static_cast<unsigned long long>(m.tracking_trips),
                    static_cast<unsigned long long>(m.drift_trips), m.max_off_mm, m.off_at_trip_mm);
      CHECK(m.hold_ok);
      if (sc.max_off_mm > 0.0 && m.max_off_mm > sc.max_off_mm)
        std::printf("  %s, plant %d: the piston %.2f mm off its target (bound %.1f)\n", sc.name,
                    static_cast<int>(pr), m.max_off_mm, sc.max_off_mm);
      if (sc.max_off_mm > 0.0) CHECK(m.max_off_mm <= sc.max_off_mm);
      if (sc.never_acts && m.acted_during) std::printf("  %s, plant %d: acted during the fault\n", sc.name,
                                                       static_cast<int>(pr));
      if (sc.never_acts) CHECK(!m.acted_during);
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
    char off[48] = "—";
    if (sc.max_off_mm > 0.0) std::snprintf(off, sizeof off, "%.2f (≤ %.1f)", worst_off, sc.max_off_mm);
    const std::string cells[] = {
        std::to_string(n), sc.name, sc.injected,
        detected ? (sc.bits ? bit_names(bits) : "the valve driver's command timeout") : "—",
        detected ? std::to_string(worst) : any_tripped ? "partly" : "not detected",
        sc.bound == kNone ? "no trip" : "≤ " + std::to_string(sc.bound), sc.note, travel, off,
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
  CHECK(n >= 45);
}

TEST_CASE("a second sender costs genuine traffic no latency: a new reference acts at the tick it arrives") {
  // The reference stream's two-sender monitor acts on the first collision (sender_limit 1) and
  // holds nothing: a new target is not kept back until the next frame confirms it. Measured here:
  // the tick a reference step arrives is the tick the valve command answers it, on both plants.
  for (const PlantPreset pr : {PlantPreset::Paper, PlantPreset::Truck}) {
    PlantNodeConfig pc;
    pc.plant = valveset_plant(1, pr);
    pc.plant.x1_noise = 5e-6;
    pc.plant.p_noise = 200.0;
    pc.plant.seed = 7;
    Bench b(default_config(1), pc);
    b.record = false;
    for (int k = 0; k < kOnset; ++k) b.step(2e-3);
    const ControllerTick before = b.step(2e-3);  // tick kOnset: no new reference (sent at multiples of 10)
    CHECK(!before.cmd.supply);
    int answered = -1;
    for (int k = kOnset + 1; k < kOnset + 40 && answered < 0; ++k) {
      const ControllerTick t = b.step(12e-3);  // the step's first frame goes out at the next multiple of 10
      if (t.cmd.supply) answered = k;
    }
    const int arrived = (kOnset / 10 + 1) * 10;
    std::printf("  reference step 2 -> 12 mm, plant %d: arrived at tick %d, supply commanded at tick %d\n",
                static_cast<int>(pr), arrived, answered);
    CHECK(answered == arrived);
  }
}

TEST_CASE("pressure ramps of either sign, 0.01 to 1 bar/s: the safe state before the real piston is 2 mm off its "
          "target, paper and truck plants") {
  const double rates[] = {0.01, 0.03, 0.1, 0.3, 1.0, -0.03, -0.3, -1.0};  // [bar/s]
  for (const double r : rates) {
    for (const PlantPreset pr : {PlantPreset::Paper, PlantPreset::Truck}) {
      // The same run as rows 37-38: the ramp from the onset, a step 3 -> 12 mm, 30 s at most.
      const Scenario sc{"ramp", "", K::PressureDrift, true, r * 1e5, NodeFault::None, 3e-3, 12e-3,
                        fault::kModelInconsistent, 30000, "", SafeState::Hold, false, 30000, 0, 2.0};
      const Measured m = run(sc, pr);
      std::printf("  pressure ramp %+.2f bar/s, plant %d: detection %d ticks (tracking %llu, drift %llu), the real "
                  "piston %.2f mm off at the trip, %.2f mm at most\n", r, static_cast<int>(pr), m.detect,
                  static_cast<unsigned long long>(m.tracking_trips), static_cast<unsigned long long>(m.drift_trips),
                  m.off_at_trip_mm, m.max_off_mm);
      // The 2 mm over the whole fault, tripped or not, at every rate here; from 0.03 bar/s
      // on a trip. (At 0.01 bar/s the truck's piston stays within 1.1 mm of its target for the
      // 30 s: no trip.) At 1 bar/s the force creep trips (measured: 1.49 mm at the trip on the
      // truck, 1.38 mm on the paper plant for -1 bar/s; the creep rule alone: 1.92 and 2.12 mm).
      CHECK(m.max_off_mm <= 2.0);
      if (std::fabs(r) >= 0.03) CHECK(m.detect != kNone);
      CHECK(m.hold_ok);
    }
  }
}

TEST_MAIN()
