// libFuzzer target for the deploy controller node (cpp/node/controller_node.hpp): a
// fuzzer-chosen configuration, then a program of 1 ms periods, each feeding fuzzer-chosen
// frames (well-formed sensor and reference frames, garbage frames under any ID), bus events,
// loop timing and read backlogs, then one tick at a fuzzer-chosen time. After every tick an
// oracle, independent of the node's own guard, checks what the node sent:
//   - the valve command frame decodes, says what the tick says, and never opens both valves;
//   - a valve opens only as the timing limits of the configured valveset allow: its minimum
//     open interval (per valve, or shared), its minimum off time and the changeover;
//   - a safe node never supplies air, and with SafeState::Hold keeps both valves closed;
//     a node that is neither safe nor enabled keeps both valves closed;
//   - the shutdown frame closes both valves;
//   - a holding escalation monitor (E2E window, two senders, frame loss, overruns) means the
//     safe state, and the supervisor frame sent with each status decodes.
// Configuration byte 0 bit 7 picks the E2E CRC variant; a sensor skip byte of 0xE0..0xEF
// sends a forger's frame (counter + 1, other position) after the genuine one. The start time's
// top bit turns SecOC on (a stand-in MAC, tests/cpp/test_mac.hpp): each sensor and reference
// frame is then followed by its authentication frame, which a skip / flag byte may tamper
// with (MAC, freshness, length) or leave out, and garbage may land on the authentication IDs;
// the oracle adds that every valve command carries an authentication frame that verifies with
// a fresh value, as the valve driver checks it.
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "can/frames.hpp"
#include "can/secoc.hpp"
#include "controller/controller.hpp"
#include "fuzz_input.hpp"
#include "node/controller_node.hpp"
#include "test_mac.hpp"

using namespace clutchctl;
using namespace clutchctl::node;

namespace {

constexpr std::int64_t kMs = 1000000;
constexpr int kMaxPeriods = 3000;  // bounds one execution (a few ms)

std::int64_t limit_ticks(double s, double period) {  // as the guard counts: whole periods
  return static_cast<std::int64_t>(std::ceil(s / period - 1e-9));
}

// The valve timing rules, counted in ticks, from what was sent.
struct TimingOracle {
  std::int64_t interval, off, change;
  bool shared;
  bool open[2] = {false, false};
  std::int64_t last_open[2] = {-(1LL << 40), -(1LL << 40)};  // tick of the latest opening
  std::int64_t closed_at[2] = {-(1LL << 40), -(1LL << 40)};  // first tick of the closed run
  std::int64_t last_any_open = -(1LL << 40);

  void check(std::int64_t n, const bool now[2]) {
    for (int i = 0; i < 2; ++i) {
      if (!now[i] || open[i]) continue;  // only openings are limited (closing may be forced)
      const int o = 1 - i;
      FUZZ_CHECK(!now[o]);
      FUZZ_CHECK(n - (shared ? last_any_open : last_open[i]) >= interval);
      FUZZ_CHECK(n - closed_at[i] >= off);
      FUZZ_CHECK(open[o] ? change == 0 : n - closed_at[o] >= change);
    }
    for (int i = 0; i < 2; ++i) {
      if (now[i] && !open[i]) last_open[i] = last_any_open = n;
      if (!now[i] && open[i]) closed_at[i] = n;
      open[i] = now[i];
    }
  }
};

TxFrame frame(std::uint32_t id) {
  TxFrame f;
  f.id = id;
  return f;
}

// SecOC's side of the harness: signs the frames it feeds, tampered as the fuzzer says.
struct Signer {
  helpers::TestMac& mac;
  can::secoc::Sender sensor{1000}, reference{5000};
  // b: 0..11 genuine, 12 MAC flipped, 13 freshness replayed, 14 truncated, 15 left out.
  void follow(ControllerNode& node, const TxFrame& f, std::uint32_t auth_id, std::uint16_t data_id,
              can::secoc::Sender& s, std::uint8_t b, std::int64_t now) {
    TxFrame a = frame(auth_id);
    a.dlc = can::secoc::kAuthDlc;
    const std::uint64_t fv = s.next();
    if (!s.sign(mac, data_id, f.data, f.dlc, a.data)) return;
    switch (b & 15) {
      case 12: a.data[5] ^= 0x40; break;
      case 13: FUZZ_CHECK(can::secoc::sign(mac, data_id, f.data, f.dlc, fv > 1 ? fv - 1 : fv, a.data)); break;
      case 14: a.dlc = 4; break;
      case 15: return;
      default: break;
    }
    node.on_frame(a.id, a.data, a.dlc, now);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);

  // The configuration, as clutchd's parser builds it from a valveset and a type.
  const std::uint8_t c0 = in.u8(), c1 = in.u8();
  const int valveset = 1 + (c0 & 1);
  const auto type = static_cast<ControllerType>(1 + (c0 >> 1) % 6);
  ControllerNodeConfig cfg;
  cfg.controller = valveset_controller(valveset, type);
  cfg.controller.robust = valveset_controller(valveset, ControllerType::Robust).robust;
  cfg.controller.pid = valveset_controller(valveset, ControllerType::Pid).pid;
  cfg.controller.smc = valveset_controller(valveset, ControllerType::Smc).smc;
  cfg.safe_state = (c1 & 1) ? SafeState::Exhaust : SafeState::Hold;
  cfg.recovery = (c1 & 2) ? Recovery::EnableToggle : Recovery::Auto;
  cfg.stale_hold_ticks = (c1 >> 2) & 3;
  cfg.recovery_frames = 1 + ((c1 >> 4) & 7);
  cfg.status_every = 1 + (c1 >> 7) * 9;
  cfg.e2e.profile = (c0 & 0x80) ? can::E2EProfile::AutosarP1 : can::E2EProfile::Clutchctl;
  const can::E2EProfile profile = cfg.e2e.profile;
  if (!cfg.validate().empty()) return 0;
  const std::uint32_t start = in.u32();
  const bool secoc = (start >> 31) != 0;
  helpers::TestMac mac;
  ControllerNode node = secoc ? ControllerNode(cfg, mac, 1, 0) : ControllerNode(cfg);
  Signer signer{mac};
  can::secoc::Receiver driver(can::kValveCmdDataId, 0);  // the valve driver's check

  const ValveTimingParams& tp = cfg.controller.timing;
  const double T = cfg.controller.period;
  TimingOracle oracle{limit_ticks(tp.min_open_interval, T), limit_ticks(tp.min_off, T),
                      limit_ticks(tp.changeover, T), tp.shared_interval};

  std::int64_t now = static_cast<std::int64_t>(start & 0x7FFFFFFFu) * kMs;  // any start time
  std::uint8_t sensor_counter = 0, ref_counter = 0;
  std::uint64_t overruns = 0;
  for (int n = 0; n < kMaxPeriods && !in.empty(); ++n) {
    const std::uint8_t ops = in.u8();
    if (ops & 0x10) {
      overruns += in.u8() & 3;
      node.on_timing(static_cast<std::int64_t>(in.u16()) * 1000, overruns);
    }
    if (ops & 0x01) {  // a sensor frame as the sensor node sends it (counter may skip)
      TxFrame f = frame(cfg.ids.sensor);
      const std::uint8_t skip = in.u8();
      if (skip >= 0xF0) sensor_counter = static_cast<std::uint8_t>((sensor_counter + skip) % 15);
      const double x1 = in.in_range(-3e-3, 30e-3), p = in.in_range(0.5e5, 12e5);
      can::encode(can::SensorFrame{x1, p, sensor_counter}, f.data, profile);
      sensor_counter = can::next_counter(sensor_counter);
      node.on_frame(f.id, f.data, f.dlc, now);
      if (secoc) signer.follow(node, f, cfg.ids.sensor_auth, can::kSensorDataId, signer.sensor, skip, now);
      if ((skip & 0xF0) == 0xE0) {  // a second sender: the genuine counter + 1, another position
        can::encode(can::SensorFrame{x1 + 1e-3 * (skip & 0x0F), p, sensor_counter}, f.data, profile);
        node.on_frame(f.id, f.data, f.dlc, now);
        if (secoc) signer.follow(node, f, cfg.ids.sensor_auth, can::kSensorDataId, signer.sensor, 12, now);
      }
    }
    if (ops & 0x02) {  // a reference frame as the TCU sends it
      TxFrame f = frame(cfg.ids.reference);
      const std::uint8_t b = in.u8();
      const double x_ref = in.in_range(-2e-3, 28e-3);
      can::encode(can::ReferenceFrame{x_ref, (b & 1) != 0, static_cast<can::TypeCode>((b >> 1) % 7),
                                      ref_counter},
                  f.data, profile);
      ref_counter = can::next_counter(ref_counter);
      node.on_frame(f.id, f.data, f.dlc, now);
      if (secoc) signer.follow(node, f, cfg.ids.reference_auth, can::kReferenceDataId, signer.reference, b >> 4, now);
    }
    if (ops & 0x04) {  // garbage: any of the node's IDs or another, any DLC, any bytes
      const std::uint8_t b = in.u8();
      const std::uint32_t other = static_cast<std::uint32_t>(in.u16() & 0x7FF);
      const std::uint32_t ids[4] = {cfg.ids.sensor, cfg.ids.reference, cfg.ids.valve_cmd,
                                    secoc && (other & 1) ? (other & 2 ? cfg.ids.sensor_auth : cfg.ids.reference_auth)
                                                         : other};
      std::uint8_t d[8];
      in.bytes(d, 8);
      node.on_frame(ids[b & 3], d, static_cast<std::uint8_t>((b >> 2) % 10), now);
    }
    if (ops & 0x08) node.on_bus_event(static_cast<BusEvent>(1 + in.u8() % 5));
    if (ops & 0x20) node.on_rx_backlog();
    // The tick's time: on the period, jittered, or after a gap (or a step back in time).
    std::int64_t dt = kMs;
    switch (ops >> 6) {
      case 1: dt += static_cast<std::int8_t>(in.u8()) * 10000; break;
      case 2: dt = static_cast<std::int64_t>(in.u16()) * 10000; break;
      case 3: dt = -static_cast<std::int64_t>(in.u8()) * 1000; break;
      default: break;
    }
    now += dt;

    const ControllerTick t = node.tick(now);
    can::ValveCmdFrame v;
    FUZZ_CHECK(t.valve.id == cfg.ids.valve_cmd);
    FUZZ_CHECK(can::decode(t.valve.data, t.valve.dlc, v, profile) == can::DecodeStatus::Ok);
    FUZZ_CHECK(v.supply == t.cmd.supply && v.exhaust == t.cmd.exhaust);
    FUZZ_CHECK(!(v.supply && v.exhaust));
    FUZZ_CHECK(t.has_valve_auth == secoc);
    if (secoc) {  // the driver takes the command only with it: it must verify, freshly
      std::uint8_t out[8], out_dlc = 0;
      driver.hold(t.valve.data, t.valve.dlc);
      FUZZ_CHECK(t.valve_auth.id == cfg.ids.valve_cmd_auth);
      FUZZ_CHECK(driver.verify(mac, t.valve_auth.data, t.valve_auth.dlc, out, out_dlc) == can::secoc::Verdict::Ok);
    }
    const bool sent[2] = {v.supply, v.exhaust};
    oracle.check(n, sent);
    FUZZ_CHECK(t.safe == node.safe());
    if (node.supervisor_state().escalation != 0) FUZZ_CHECK(t.safe);
    if (t.has_status) {
      can::SupervisorFrame s;
      FUZZ_CHECK(can::decode(t.supervisor.data, t.supervisor.dlc, s, profile) == can::DecodeStatus::Ok);
      FUZZ_CHECK(s.escalation == node.supervisor_state().escalation);
    }
    if (t.safe) {
      FUZZ_CHECK(!v.supply);
      if (cfg.safe_state == SafeState::Hold) FUZZ_CHECK(!v.exhaust);
    } else if (!t.enabled) {
      FUZZ_CHECK(!v.supply && !v.exhaust);
    }
    if (ops & 0x08) node.on_bus_event((in.u8() & 1) ? BusEvent::TxOk : BusEvent::TxFailed);
  }
  // The frame sent on exit closes both valves, whatever the state.
  const TxFrame last = node.shutdown_frame();
  can::ValveCmdFrame v;
  FUZZ_CHECK(can::decode(last.data, last.dlc, v, profile) == can::DecodeStatus::Ok && !v.supply && !v.exhaust);
  return 0;
}
