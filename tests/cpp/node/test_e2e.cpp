// E2E supervision (node/e2e.hpp) and escalation (node/supervisor.hpp): every transition of the
// AUTOSAR E2E state machine, the profile 1 CRC against its published check values, a second
// sender on the sensor ID (counter = genuine + 1, counter back and forth, same counter with
// other content), intermittent corruption, persistent frame loss and persistent overruns, each
// tripping within a stated number of ticks, and the supervisor frame that reports it.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include "alloc_counter.hpp"
#include "check.hpp"
#include "node/config.hpp"
#include "node/e2e.hpp"
#include "node_helpers.hpp"

using namespace helpers;
namespace fault = can::fault;
namespace esc = can::escalation;

namespace {

constexpr double kP = 1.5e5;  // a plausible chamber pressure [Pa]

E2EWindowParams small_window() {
  E2EWindowParams p;
  p.window_size = 5;
  p.min_ok_init = 3;
  p.max_error_init = 1;
  p.min_ok_valid = 3;
  p.max_error_valid = 1;
  p.min_ok_invalid = 4;
  p.max_error_invalid = 0;
  return p;
}

// A node fed by a correct sensor and TCU, one frame each per tick (reference every 10 ms). The
// reading is fixed, so the rationality monitors are off (fixed_sensor_config): these tests
// measure the E2E and escalation monitors alone.
struct Loop {
  ControllerNode n;
  Sender sns, tcu;
  std::int64_t now = 0;
  explicit Loop(const ControllerNodeConfig& c = fixed_sensor_config()) : n(c) {}
  void reference() {
    if ((now / kMs) % 10 == 0) feed(n, tcu.reference(10e-3, true), now);
  }
  ControllerTick tick() {
    const ControllerTick t = n.tick(now);
    now += kMs;
    return t;
  }
  ControllerTick step(bool sensor = true) {
    if (sensor) feed(n, sns.sensor(5e-3, kP), now);
    reference();
    return tick();
  }
  void warm_up() {
    for (int i = 0; i < 40; ++i) step();
  }
};

// Ticks from the first faulty frame (tick 1) to the first safe tick, at most `limit`; -1: none.
template <class Step> int ticks_to_trip(int limit, Step step) {
  for (int k = 1; k <= limit; ++k)
    if (step(k).safe) return k;
  return -1;
}

TxFrame corrupted(TxFrame f) {
  f.data[4] ^= 0x40;
  return f;
}

}  // namespace

// ---- the state machine, transition by transition --------------------------------------------

TEST_CASE("E2E state machine: NoData ignores errors and starts Init on the first good frame") {
  E2EStateMachine sm(small_window());
  CHECK(sm.state() == E2EState::NoData);
  CHECK(sm.check(E2EStatus::Error) == E2EState::NoData);
  CHECK(sm.error_count() == 0);  // not added
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Init);
  CHECK(sm.ok_count() == 1);
  E2EStateMachine r(small_window());
  CHECK(r.check(E2EStatus::Repeated) == E2EState::Init);  // data arrived, if not new
  CHECK(r.ok_count() == 0);
}

TEST_CASE("E2E state machine: Init to Valid at MinOkStateInit, Init to Invalid above MaxErrorStateInit") {
  E2EStateMachine sm(small_window());
  sm.check(E2EStatus::Ok);
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Init);  // 2 OK < 3
  CHECK(sm.check(E2EStatus::Error) == E2EState::Init);  // 1 error = MaxErrorStateInit
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Valid);    // 3 OK
  E2EStateMachine bad(small_window());
  bad.check(E2EStatus::Ok);
  bad.check(E2EStatus::Error);
  CHECK(bad.state() == E2EState::Init);
  CHECK(bad.check(E2EStatus::Error) == E2EState::Invalid);  // 2 errors > 1
}

TEST_CASE("E2E state machine: Valid stays on OK, turns Invalid on errors or on too few OK frames") {
  E2EStateMachine sm(small_window());
  for (int i = 0; i < 5; ++i) sm.check(E2EStatus::Ok);
  CHECK(sm.state() == E2EState::Valid);
  CHECK(sm.check(E2EStatus::Error) == E2EState::Valid);  // 1 error = MaxErrorStateValid
  CHECK(sm.check(E2EStatus::Error) == E2EState::Invalid);
  CHECK(sm.error_count() == 2);
  // Too few OK frames: repeated and wrong-sequence frames count as neither OK nor error.
  E2EStateMachine rep(small_window());
  for (int i = 0; i < 5; ++i) rep.check(E2EStatus::Ok);
  CHECK(rep.check(E2EStatus::Repeated) == E2EState::Valid);  // 4 OK
  CHECK(rep.check(E2EStatus::WrongSequence) == E2EState::Valid);  // 3 OK
  CHECK(rep.error_count() == 0);
  CHECK(rep.check(E2EStatus::Repeated) == E2EState::Invalid);  // 2 OK < 3
}

TEST_CASE("E2E state machine: Invalid back to Valid only at MinOkStateInvalid and MaxErrorStateInvalid") {
  E2EStateMachine sm(small_window());
  for (int i = 0; i < 5; ++i) sm.check(E2EStatus::Ok);
  sm.check(E2EStatus::Error);
  sm.check(E2EStatus::Error);
  CHECK(sm.state() == E2EState::Invalid);
  // Window: OK OK OK E E -> the errors leave after 5 more frames; 4 OK and 0 errors needed.
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Invalid);
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Invalid);
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Invalid);
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Invalid);  // one error still in the window
  CHECK(sm.error_count() == 1);
  CHECK(sm.check(E2EStatus::Ok) == E2EState::Valid);
  CHECK(sm.ok_count() == 5);
  sm.reset();
  CHECK(sm.state() == E2EState::NoData);
  CHECK(sm.ok_count() == 0);
}

TEST_CASE("E2E loss monitor: the stream's first frame is no loss, a counter gap counts its frames") {
  E2EMonitor m{E2EWindowParams{}};
  std::uint8_t d[8] = {0, 3, 0, 0, 0, 0, 0, 0};  // the counter in the low nibble of byte 1
  m.on_frame(true, can::CounterStatus::Initial, d);
  CHECK(m.lost() == 0);  // nothing came before it to be lost
  d[1] = 4;
  m.on_frame(true, can::CounterStatus::Ok, d);
  CHECK(m.lost() == 0);
  d[1] = 7;  // 5 and 6 lost
  m.on_frame(true, can::CounterStatus::OkSomeLost, d);
  CHECK(m.lost() == 2);
}

TEST_CASE("E2E loss monitor: a frame with no counter gap to the last accepted one is no loss") {
  // A forger's jump (evidence, not accepted) re-references the counter tracker but not the
  // monitor's last frame; the genuine sender's next frame then repeats that last counter, which
  // the tracker calls a wrong sequence: against the last accepted frame nothing is missing.
  E2EMonitor m{E2EWindowParams{}};
  std::uint8_t d[8] = {0, 14, 0, 0, 0, 0, 0, 0};
  m.on_frame(true, can::CounterStatus::Initial, d);
  d[1] = 7;  // 8 back from 14: two-sender evidence
  d[2] = 1;
  m.on_frame(true, can::CounterStatus::WrongSequence, d);
  CHECK(m.conflicts() == 1);
  d[1] = 14;
  d[2] = 0;
  m.on_frame(true, can::CounterStatus::WrongSequence, d);
  CHECK(m.conflicts() == 1);
  CHECK(m.lost() == 0);
}

TEST_CASE("E2E loss monitor: a forward jump too long for the counter check is accepted and its gap counted") {
  // One sender that lost more frames than the counter check allows (WrongSequence, a jump forward
  // of under kBackDelta: no two-sender evidence): its frame becomes the last accepted one and the
  // frames it skipped count as lost, so that a stream losing frames reaches the loss limit.
  E2EMonitor m{E2EWindowParams{}};
  std::uint8_t d[8] = {0, 3, 0, 0, 0, 0, 0, 0};
  m.on_frame(true, can::CounterStatus::Initial, d);
  d[1] = 9;  // 4 .. 8 lost: a jump of 6
  m.on_frame(true, can::CounterStatus::WrongSequence, d);
  CHECK(m.conflicts() == 0);
  CHECK(m.lost() == 5);
  d[1] = 10;  // in sequence after the accepted jump: nothing more lost
  m.on_frame(true, can::CounterStatus::Ok, d);
  CHECK(m.lost() == 5);
}

TEST_CASE("E2E loss monitor: a corrupted frame fills one slot of the next gap only, not of later ones") {
  // A frame that arrived corrupted is no loss: the gap to the next accepted frame is counted less
  // it. Once a frame is accepted that frame is used up: a real gap after it counts in full.
  E2EMonitor m{E2EWindowParams{}};
  std::uint8_t d[8] = {0, 3, 0, 0, 0, 0, 0, 0};
  m.on_frame(true, can::CounterStatus::Initial, d);
  d[1] = 4;  // arrives corrupted: its counter is not read
  m.on_frame(false, can::CounterStatus::Ok, d);
  CHECK(m.lost() == 0);
  d[1] = 5;  // the gap over 4 is the corrupted frame: nothing lost
  m.on_frame(true, can::CounterStatus::OkSomeLost, d);
  CHECK(m.lost() == 0);
  d[1] = 7;  // 6 lost, with no corrupted frame since 5
  m.on_frame(true, can::CounterStatus::OkSomeLost, d);
  CHECK(m.lost() == 1);
  d[1] = 10;  // 8 and 9 lost
  m.on_frame(true, can::CounterStatus::OkSomeLost, d);
  CHECK(m.lost() == 3);
}

TEST_CASE("E2E status mapping: decode failures are errors, accepted counters OK") {
  using CS = can::CounterStatus;
  CHECK(e2e_status(false, CS::Ok) == E2EStatus::Error);
  CHECK(e2e_status(true, CS::Initial) == E2EStatus::Ok);
  CHECK(e2e_status(true, CS::OkSomeLost) == E2EStatus::Ok);
  CHECK(e2e_status(true, CS::Repeated) == E2EStatus::Repeated);
  CHECK(e2e_status(true, CS::WrongSequence) == E2EStatus::WrongSequence);
  CHECK(e2e_status(true, CS::Invalid) == E2EStatus::Error);
}

TEST_CASE("E2E parameters: each count within its window, messages name the field") {
  ControllerNodeConfig c = default_config();
  CHECK(c.validate().empty());
  c.e2e.sensor.min_ok_valid = 21;
  CHECK(c.validate() == "e2e.sensor.min_ok_valid must be at most window_size (20) (got 21)");
  c = default_config();
  c.e2e.reference.window_size = 64;
  CHECK(c.validate().find("e2e.reference.window_size must be in [1, 63]") == 0);
  c = default_config();
  c.escalation.overrun_limit = 0;
  CHECK(c.validate().find("escalation.overrun_limit must be in [1, 1000]") == 0);
  c = default_config();
  c.e2e.sensor.sender_limit = 30;
  CHECK(c.validate().find("e2e.sensor.sender_limit must be") == 0);
}

TEST_CASE("E2E configuration keys: safety.e2e.* and safety.escalation.*, errors name the key and line") {
  using node::parse_config;
  const DaemonConfig d = parse_config(
      "[safety.e2e]\nprofile = \"autosar_p1\"\n[safety.e2e.sensor]\nwindow_size = 30\nmin_ok_valid = 25\n"
      "[safety.escalation]\noverrun_limit = 5\n",
      "x.toml");
  CHECK(d.node.e2e.profile == can::E2EProfile::AutosarP1);
  CHECK(d.node.e2e.sensor.window_size == 30);
  CHECK(d.node.e2e.sensor.min_ok_valid == 25);
  CHECK(d.node.escalation.overrun_limit == 5);
  auto error_of = [](const std::string& text) {
    try {
      parse_config(text, "x.toml");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(error_of("[safety.e2e.sensor]\nmin_ok_valid = 21\n") ==
        "x.toml:2: safety.e2e.sensor.min_ok_valid: must be at most window_size (20) (got 21)");
  CHECK(error_of("[safety.e2e]\nprofile = \"p2\"\n") ==
        "x.toml:2: safety.e2e.profile: must be \"clutchctl\" or \"autosar_p1\", got \"p2\"");
  CHECK(error_of("[safety.escalation]\noverrun_window = 0\n").find("x.toml:2: safety.escalation.overrun_window:") == 0);
  const std::string bad_id = error_of("[can]\nsupervisor_id = 0x180\n");
  CHECK(bad_id == "x.toml: the six CAN IDs must differ");
}

// ---- AUTOSAR profile 1 byte compatibility ----------------------------------------------------

TEST_CASE("profile 1 CRC: the published check values") {
  // CRC-8 SAE J1850 (AUTOSAR Crc_CalculateCRC8): "123456789" -> 0x4B; with profile 1's start
  // 0x00 and no final XOR (CRC-8/GSM-A): 0x37.
  const std::uint8_t digits[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(can::crc8_j1850(digits, 9) == 0x4B);
  CHECK(can::crc8_j1850_update(0x00, digits, 9) == 0x37);
  // The AUTOSAR CRC library's CRC8 check table.
  const struct { std::uint8_t d[9]; std::size_t n; std::uint8_t crc; } table[] = {
      {{0x00, 0x00, 0x00, 0x00}, 4, 0x59}, {{0xF2, 0x01, 0x83}, 3, 0x37},
      {{0x0F, 0xAA, 0x00, 0x55}, 4, 0x79}, {{0x00, 0xFF, 0x55, 0x11}, 4, 0xB8},
      {{0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF}, 9, 0xCB},
      {{0x92, 0x6B, 0x55}, 3, 0x8C}, {{0xFF, 0xFF, 0xFF, 0xFF}, 4, 0x74}};
  for (const auto& t : table) CHECK(can::crc8_j1850(t.d, t.n) == t.crc);
  // E2E_P01Protect, DataIDMode BOTH, Data ID 0x0123, 8 bytes, CRC offset 0, counter offset 8,
  // all data zero: counter 0 -> CRC 0xCC, counter 1 -> 0x91 (the Eclipse/ZF e2e library's test).
  std::uint8_t d[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  CHECK(can::e2e_crc(0x0123, d, can::E2EProfile::AutosarP1) == 0xCC);
  d[1] = 0x01;
  CHECK(can::e2e_crc(0x0123, d, can::E2EProfile::AutosarP1) == 0x91);
  // The default is unchanged: init and xor-out 0xFF.
  CHECK(can::e2e_crc(0x0123, d) == can::e2e_crc(0x0123, d, can::E2EProfile::Clutchctl));
  CHECK(can::e2e_crc(0x0123, d) != 0x91);
}

TEST_CASE("profile 1 frames: same bytes but the CRC, each profile refuses the other's frames") {
  const can::SensorFrame f{5e-3, kP, 7};
  std::uint8_t a[8], b[8];
  can::encode(f, a);
  can::encode(f, b, can::E2EProfile::AutosarP1);
  CHECK(std::memcmp(a + 1, b + 1, 7) == 0);  // every byte position as the DBC says
  CHECK(a[0] != b[0]);
  CHECK((b[1] & 0x0F) == 7);                 // counter in the low nibble of byte 1
  CHECK(b[0] == can::e2e_crc(can::kSensorDataId, b, can::E2EProfile::AutosarP1));
  can::SensorFrame out;
  CHECK(can::decode(b, 8, out, can::E2EProfile::AutosarP1) == can::DecodeStatus::Ok);
  CHECK(out.counter == 7);
  CHECK(can::decode(b, 8, out) == can::DecodeStatus::BadCrc);
  CHECK(can::decode(a, 8, out, can::E2EProfile::AutosarP1) == can::DecodeStatus::BadCrc);
  // A node and a plant on profile 1 close the loop; a node on the default refuses them.
  ControllerNodeConfig c = default_config();
  c.e2e.profile = can::E2EProfile::AutosarP1;
  PlantNodeConfig pc = plant_config();
  pc.e2e_profile = can::E2EProfile::AutosarP1;
  PlantNode plant(pc);
  ControllerNode node(c);
  ControllerNode other(default_config());
  const TxFrame s = plant.tick(0, 0);
  CHECK(feed(node, s, 0) == RxResult::Accepted);
  CHECK(feed(other, s, 0) == RxResult::BadCrc);
  const ControllerTick t = node.tick(0);
  CHECK(plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, 0) == RxResult::Accepted);
}

TEST_CASE("profile 1 frames: all zeros and all ones are never accepted, for every frame type") {
  for (const std::uint8_t fill : {std::uint8_t{0x00}, std::uint8_t{0xFF}}) {
    std::uint8_t d[8];
    std::memset(d, fill, 8);
    for (const can::FrameLayout& f : can::kFrames) CHECK(can::e2e_crc(f.data_id, d, can::E2EProfile::AutosarP1) != fill);
    can::SensorFrame s;
    can::ValveCmdFrame v;
    can::ReferenceFrame r;
    can::StatusFrame st;
    can::LoadEstimateFrame l;
    can::SupervisorFrame u;
    const auto p1 = can::E2EProfile::AutosarP1;
    CHECK(can::decode(d, 8, s, p1) != can::DecodeStatus::Ok);
    CHECK(can::decode(d, 8, v, p1) != can::DecodeStatus::Ok);
    CHECK(can::decode(d, 8, r, p1) != can::DecodeStatus::Ok);
    CHECK(can::decode(d, 8, st, p1) != can::DecodeStatus::Ok);
    CHECK(can::decode(d, 8, l, p1) != can::DecodeStatus::Ok);
    CHECK(can::decode(d, 8, u, p1) != can::DecodeStatus::Ok);
  }
}

// ---- a second sender on the sensor ID --------------------------------------------------------

// The finding of issue 10: a forger on the sensor ID that numbers its frames genuine + 1. Every
// forged frame is accepted and every genuine one "repeated", never two rejections in a row.
TEST_CASE("two senders: a genuine + 1 forger trips within 20 ms (4 ticks), in closed loop") {
  // The E2E monitor alone: with the rationality monitors on (the default) the forged reading's
  // jump trips PositionRate first (docs/SAFETY.md, fault matrix).
  Bench b(without_rationality(default_config()), plant_config());
  for (int i = 0; i < 300; ++i) b.step(10e-3);
  CHECK(!b.ctrl.safe());
  int tripped = -1;
  for (int k = 1; k <= 100 && tripped < 0; ++k) {
    const TxFrame g = b.plant.tick(b.now, 1);
    feed(b.ctrl, g, b.now);
    const std::uint8_t c = g.data[1] & 0x0F;
    TxFrame forged;
    forged.id = can::kSensorId;
    can::encode(can::SensorFrame{2.7e-3, kP, can::next_counter(c)}, forged.data);
    feed(b.ctrl, forged, b.now);
    if ((b.now / kMs) % 10 == 0) feed(b.ctrl, b.tcu.reference(10e-3), b.now);
    const ControllerTick t = b.ctrl.tick(b.now);
    b.plant.on_frame(t.valve.id, t.valve.data, t.valve.dlc, b.now);
    b.now += kMs;
    if (t.safe) {
      tripped = k;
      CHECK(t.active & fault::kSensorE2E);
      CHECK(b.ctrl.supervisor_state().escalation & esc::kSensorSenders);
    }
  }
  std::printf("genuine + 1 forger: tripped at tick %d\n", tripped);
  // The first tick's forged frame is only accepted; from the second on each genuine frame is a
  // conflicting duplicate: the 3rd (sender_limit) comes in tick 4.
  CHECK(tripped == 4);
  CHECK(b.ctrl.e2e(Input::Sensor).conflicts() >= 3);
  CHECK(b.ctrl.stats().escalation_trips == 1);
}

TEST_CASE("two senders: a counter that jumps back and forth trips (genuine + 2 forger)") {
  Loop l;
  l.warm_up();
  Sender forger;
  const int k = ticks_to_trip(100, [&](int) {
    const TxFrame g = l.sns.sensor(5e-3, kP);
    feed(l.n, g, l.now);
    forger.counter = can::next_counter(can::next_counter(static_cast<std::uint8_t>(g.data[1] & 0x0F)));
    feed(l.n, forger.sensor(20e-3, kP), l.now);
    l.reference();
    return l.tick();
  });
  std::printf("genuine + 2 forger: tripped at tick %d\n", k);
  CHECK(k == 4);  // as above: the 3rd counter jump back comes in tick 4
  CHECK(l.n.supervisor_state().escalation & esc::kSensorSenders);
}

TEST_CASE("two senders: duplicates with the same counter and other content trip; identical ones do not") {
  Loop l;
  l.warm_up();
  // Identical duplicates (a gateway that forwards twice): rejected as repeated, but no second sender.
  for (int i = 0; i < 50; ++i) {
    const TxFrame g = l.sns.sensor(5e-3, kP);
    feed(l.n, g, l.now);
    feed(l.n, g, l.now);
    l.reference();
    l.tick();
  }
  CHECK(!(l.n.stats().escalation_ever & esc::kSensorSenders));
  CHECK(l.n.e2e(Input::Sensor).conflicts() == 0);
  Loop m;
  m.warm_up();
  const int k = ticks_to_trip(100, [&](int) {
    const TxFrame g = m.sns.sensor(5e-3, kP);
    TxFrame other = g;
    can::SensorFrame f;
    can::decode(g.data, 8, f);
    f.x1_m += 1e-3;
    can::encode(f, other.data);  // same counter, other position
    feed(m.n, g, m.now);
    feed(m.n, other, m.now);
    m.reference();
    return m.tick();
  });
  std::printf("same counter, other content: tripped at tick %d\n", k);
  CHECK(k >= 1);
  CHECK(k <= 3);
}

// ---- intermittent corruption -------------------------------------------------------------------

TEST_CASE("50 % of the sensor frames corrupted for 1 s: trips at the 5th tick (the 3rd error) and stays safe") {
  Loop l;
  l.warm_up();
  int first = -1, safe_ticks = 0;
  for (int k = 1; k <= 1000; ++k) {
    const TxFrame g = l.sns.sensor(5e-3, kP);
    feed(l.n, k % 2 ? corrupted(g) : g, l.now);  // every other frame: never two in a row
    l.reference();
    const ControllerTick t = l.tick();
    if (t.safe && first < 0) first = k;
    safe_ticks += t.safe;
  }
  std::printf("50 %% corruption: tripped at tick %d, safe %d of 1000 ticks\n", first, safe_ticks);
  CHECK(first == 5);  // the 3rd error in the window (MaxErrorStateValid = 2): bad frames 1, 3, 5
  CHECK(safe_ticks >= 1000 - first + 1);
  CHECK(l.n.supervisor_state().sensor_e2e_state == static_cast<std::uint8_t>(E2EState::Invalid));
  // And the way back: Valid once at most 2 slots of the window are not OK, then recovery_frames.
  int back = -1;
  for (int k = 1; k <= 100 && back < 0; ++k)
    if (!l.step().safe) back = k;
  std::printf("50 %% corruption: recovered %d ticks after it ended\n", back);
  CHECK(back >= 18);  // the window's errors age out first
  CHECK(back <= 30);
}

TEST_CASE("50 % of the reference frames corrupted: the reference stream trips") {
  Loop l;
  l.warm_up();
  int first = -1;
  for (int k = 1; k <= 1000 && first < 0; ++k) {
    feed(l.n, l.sns.sensor(5e-3, kP), l.now);
    if ((l.now / kMs) % 10 == 0) {
      const TxFrame r = l.tcu.reference(10e-3, true);
      feed(l.n, (l.now / kMs / 10) % 2 ? corrupted(r) : r, l.now);
    }
    if (l.tick().safe) first = k;
  }
  std::printf("50 %% reference corruption: tripped at tick %d\n", first);
  CHECK(first > 0);
  CHECK(first <= 60);  // the 3rd erroneous reference of the window: 5 frames at 10 ms
  CHECK(l.n.stats().faults_ever & fault::kReferenceE2E);
}

// ---- escalation --------------------------------------------------------------------------------

TEST_CASE("persistent overruns: a loop overrunning every period trips at the 200th tick") {
  Loop l;
  l.warm_up();
  std::uint64_t overruns = 0;
  const int k = ticks_to_trip(1000, [&](int) {
    l.n.on_timing(1500000, ++overruns);
    return l.step();
  });
  std::printf("overrun every period: tripped at tick %d\n", k);
  CHECK(k == 200);  // overrun_limit = 200 of the last overrun_window = 1000 ticks
  CHECK(l.n.stats().escalation_ever & esc::kOverrun);
  CHECK(l.n.supervisor_state().overrun_ticks == 200);
  // Overruns in 1 of 10 ticks close the valves for their tick and never trip; nor does a burst
  // of 100 overrunning ticks on top (each missing 3 periods: 400 ms on a very busy machine).
  Loop m;
  m.warm_up();
  std::uint64_t o = 0;
  bool tripped = false;
  for (int i = 1; i <= 2000; ++i) {
    if (i % 10 == 0) m.n.on_timing(1500000, ++o);
    tripped |= m.step().safe;
  }
  for (int i = 1; i <= 100; ++i) {
    m.n.on_timing(3000000, o += 3);
    tripped |= m.step().safe;
  }
  CHECK(!tripped);
  CHECK(m.n.stats().gap_ticks == 300);
}

TEST_CASE("persistent frame loss: every other sensor frame lost trips within 40 ticks, no timeout needed") {
  Loop l;
  l.warm_up();
  const int k = ticks_to_trip(1000, [&](int i) {
    const TxFrame g = l.sns.sensor(5e-3, kP);
    if (i % 2 == 0) feed(l.n, g, l.now);  // counter gaps of 1: each accepted, never a timeout
    l.reference();
    return l.tick();
  });
  std::printf("every other frame lost: tripped at tick %d\n", k);
  CHECK(k > 0);
  CHECK(k <= 40);  // loss_limit = 20 lost frames, one per received frame
  CHECK(l.n.stats().escalation_ever & esc::kSensorLoss);
  CHECK(!(l.n.stats().faults_ever & fault::kSensorTimeout));
}

// ---- visibility ----------------------------------------------------------------------------------

TEST_CASE("supervisor frame: with every status frame, E2E states, window counts, escalation") {
  Loop l;
  int frames = 0;
  can::SupervisorFrame s{};
  for (int i = 0; i < 40; ++i) {
    const ControllerTick t = l.step();
    if (t.has_status) {
      ++frames;
      CHECK(t.supervisor.id == can::kSupervisorId);
      CHECK(can::decode(t.supervisor.data, t.supervisor.dlc, s) == can::DecodeStatus::Ok);
    }
  }
  CHECK(frames == 4);
  CHECK(s.sensor_e2e_state == static_cast<std::uint8_t>(E2EState::Valid));
  CHECK(s.reference_e2e_state == static_cast<std::uint8_t>(E2EState::Init));  // 4 of 15 references
  CHECK(s.sensor_ok == 20);
  CHECK(s.sensor_errors == 0);
  CHECK(s.reference_ok == 4);
  CHECK(s.escalation == 0);
  for (int i = 0; i < 3; ++i) {
    feed(l.n, corrupted(l.sns.sensor(5e-3, kP)), l.now);
    l.step();
  }
  const can::SupervisorFrame now = l.n.supervisor_state();
  CHECK(now.sensor_errors == 3);
  CHECK(now.sensor_e2e_state == static_cast<std::uint8_t>(E2EState::Invalid));
  CHECK(now.escalation & esc::kSensorWindow);
}

TEST_CASE("E2E supervision allocates nothing per frame or tick") {
  Loop l;
  l.warm_up();
  const TxFrame g = l.sns.sensor(5e-3, kP);
  const long before = alloc_counter::count();
  for (int i = 0; i < 100; ++i) {
    feed(l.n, g, l.now);  // repeated
    feed(l.n, corrupted(g), l.now);
    l.n.on_timing(0, static_cast<std::uint64_t>(i));
    l.step();
  }
  CHECK(alloc_counter::count() == before);
}

TEST_MAIN()

TEST_CASE("E2E parameters at their edges: a count may equal its window, one more is refused") {
  // "At most": sender_limit = sender_window (every frame of the window two-sender evidence) and a
  // count = window_size are valid; one more is refused with its name.
  ControllerNodeConfig c = default_config();
  c.e2e.sensor.sender_limit = c.e2e.sensor.sender_window;
  c.e2e.reference.min_ok_valid = c.e2e.reference.window_size;
  CHECK(c.validate().empty());
  c.e2e.sensor.sender_limit = c.e2e.sensor.sender_window + 1;
  CHECK(c.validate() == "e2e.sensor.sender_limit must be at most sender_window (20) (got 21)");
  c = default_config();
  c.e2e.reference.max_error_invalid = c.e2e.reference.window_size + 1;
  CHECK(c.validate() == "e2e.reference.max_error_invalid must be at most window_size (20) (got 21)");
}
