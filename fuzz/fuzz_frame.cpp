// libFuzzer target for one frame codec of cpp/can/frames.hpp, chosen at build time by
// FUZZ_FRAME (SensorFrame, ValveCmdFrame, ReferenceFrame, StatusFrame, LoadEstimateFrame,
// SupervisorFrame). Input byte 0 picks the E2E CRC variant (bit 1: AUTOSAR profile 1) and the
// direction (bit 0):
//   even: decode arbitrary bytes (then dlc, 8 data bytes). Whatever the bytes, decode must
//         either refuse them and write the safe value, or accept them with a valid counter and
//         codes, and an accepted frame must survive encode -> decode unchanged.
//   odd:  encode arbitrary field values (any double, any enum byte). The result must never
//         fail its own CRC, DLC or counter check, and both valves open is never sent.
#include <cstddef>
#include <cstdint>

#include "can/frames.hpp"
#include "fuzz_input.hpp"

using namespace clutchctl::can;
using fuzz::same;

namespace {

[[maybe_unused]] bool eq(const SensorFrame& a, const SensorFrame& b) {
  return same(a.x1_m, b.x1_m) && same(a.p_pa, b.p_pa) && a.counter == b.counter;
}
[[maybe_unused]] bool eq(const ValveCmdFrame& a, const ValveCmdFrame& b) {
  return a.supply == b.supply && a.exhaust == b.exhaust && a.counter == b.counter;
}
[[maybe_unused]] bool eq(const ReferenceFrame& a, const ReferenceFrame& b) {
  return same(a.x1_ref_m, b.x1_ref_m) && a.enable == b.enable && a.type_request == b.type_request &&
         a.counter == b.counter;
}
[[maybe_unused]] bool eq(const StatusFrame& a, const StatusFrame& b) {
  return a.law == b.law && a.enabled == b.enabled && a.timing_limited == b.timing_limited &&
         a.off_reason == b.off_reason && a.controller_type == b.controller_type &&
         a.faults == b.faults && a.overruns == b.overruns && same(a.max_lateness_s, b.max_lateness_s) &&
         a.sensor_rx_errors == b.sensor_rx_errors && a.reference_rx_errors == b.reference_rx_errors &&
         a.counter == b.counter;
}
[[maybe_unused]] bool eq(const LoadEstimateFrame& a, const LoadEstimateFrame& b) {
  return a.mode == b.mode && a.updates == b.updates && same(a.Kl_n, b.Kl_n) &&
         same(a.Ml_n_per_m, b.Ml_n_per_m) && same(a.Ll_per_m, b.Ll_per_m) && same(a.Fc_n, b.Fc_n) &&
         same(a.p_eq_std_pa, b.p_eq_std_pa) && a.counter == b.counter;
}

[[maybe_unused]] bool eq(const SupervisorFrame& a, const SupervisorFrame& b) {
  return a.sensor_e2e_state == b.sensor_e2e_state && a.reference_e2e_state == b.reference_e2e_state &&
         a.escalation == b.escalation && a.sensor_ok == b.sensor_ok && a.sensor_errors == b.sensor_errors &&
         a.reference_ok == b.reference_ok && a.reference_errors == b.reference_errors &&
         a.overrun_ticks == b.overrun_ticks && a.sensor_lost == b.sensor_lost && a.counter == b.counter;
}

[[maybe_unused]] bool flag(fuzz::Input& in) { return (in.u8() & 1) != 0; }

// Arbitrary field values; `defined` is false when an enumeration got an undefined code (which
// the encoder saturates and the decoder may refuse as OutOfRange).
[[maybe_unused]] void fill(fuzz::Input& in, SensorFrame& f, bool& defined) {
  f.x1_m = in.raw_double();
  f.p_pa = in.raw_double();
  f.counter = in.u8();
  defined = true;
}
[[maybe_unused]] void fill(fuzz::Input& in, ValveCmdFrame& f, bool& defined) {
  f.supply = flag(in);
  f.exhaust = flag(in);
  f.counter = in.u8();
  defined = true;
}
[[maybe_unused]] void fill(fuzz::Input& in, ReferenceFrame& f, bool& defined) {
  f.x1_ref_m = in.raw_double();
  f.enable = flag(in);
  const std::uint8_t t = in.u8();
  f.type_request = static_cast<TypeCode>(t);
  f.counter = in.u8();
  defined = t <= 6;
}
[[maybe_unused]] void fill(fuzz::Input& in, StatusFrame& f, bool& defined) {
  const std::uint8_t law = in.u8(), reason = in.u8(), type = in.u8();
  f.law = static_cast<LawCode>(law);
  f.enabled = flag(in);
  f.timing_limited = flag(in);
  f.off_reason = static_cast<OffReasonCode>(reason);
  f.controller_type = static_cast<TypeCode>(type);
  f.faults = in.u16();
  f.overruns = in.u8();
  f.max_lateness_s = in.raw_double();
  f.sensor_rx_errors = in.u8();
  f.reference_rx_errors = in.u8();
  f.counter = in.u8();
  defined = law <= 2 && reason <= 8 && type <= 6;
}
[[maybe_unused]] void fill(fuzz::Input& in, LoadEstimateFrame& f, bool& defined) {
  const std::uint8_t mode = in.u8();
  f.mode = static_cast<RobustModeCode>(mode);
  f.updates = in.u8();
  f.Kl_n = in.raw_double();
  f.Ml_n_per_m = in.raw_double();
  f.Ll_per_m = in.raw_double();
  f.Fc_n = in.raw_double();
  f.p_eq_std_pa = in.raw_double();
  f.counter = in.u8();
  defined = mode <= 4;
}

[[maybe_unused]] void fill(fuzz::Input& in, SupervisorFrame& f, bool& defined) {
  f.sensor_e2e_state = in.u8() & 3;  // 2-bit fields: the node never sends more
  f.reference_e2e_state = in.u8() & 3;
  f.escalation = in.u8();
  f.sensor_ok = in.u8() & 63;
  f.sensor_errors = in.u8() & 63;
  f.reference_ok = in.u8() & 63;
  f.reference_errors = in.u8() & 63;
  f.overrun_ticks = in.u8();
  f.sensor_lost = in.u8();
  f.counter = in.u8();
  defined = true;  // SUP_Escalation uses all 8 bits (bit 7: BusTrouble)
}

// What decode must leave in `out` when it refuses a frame.
[[maybe_unused]] void check_safe(const SensorFrame& f) { FUZZ_CHECK(f.x1_m != f.x1_m && f.p_pa != f.p_pa); }
[[maybe_unused]] void check_safe(const ValveCmdFrame& f) { FUZZ_CHECK(!f.supply && !f.exhaust); }
[[maybe_unused]] void check_safe(const ReferenceFrame& f) { FUZZ_CHECK(!f.enable && f.x1_ref_m != f.x1_ref_m); }
[[maybe_unused]] void check_safe(const StatusFrame&) {}
[[maybe_unused]] void check_safe(const LoadEstimateFrame&) {}
[[maybe_unused]] void check_safe(const SupervisorFrame& f) { FUZZ_CHECK(f.escalation == 0); }

[[maybe_unused]] void check_valves(const ValveCmdFrame& f) { FUZZ_CHECK(!(f.supply && f.exhaust)); }
template <class F> void check_valves(const F&) {}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Input in(data, size);
  using Frame = FUZZ_FRAME;
  const std::uint8_t mode = in.u8();
  const E2EProfile profile = (mode & 2) ? E2EProfile::AutosarP1 : E2EProfile::Clutchctl;
  if ((mode & 1) == 0) {
    const std::uint8_t dlc = in.u8();
    std::uint8_t d[8];
    in.bytes(d, 8);
    Frame out;
    const DecodeStatus st = decode(d, dlc, out, profile);
    if (st != DecodeStatus::Ok) {
      FUZZ_CHECK(out.counter == kCounterInvalid);
      check_safe(out);
      return 0;
    }
    FUZZ_CHECK(dlc == kDlc && out.counter <= kCounterMax);
    check_valves(out);
    std::uint8_t d2[8];
    encode(out, d2, profile);
    Frame again;
    FUZZ_CHECK(decode(d2, kDlc, again, profile) == DecodeStatus::Ok);
    FUZZ_CHECK(eq(out, again));
  } else {
    Frame f;
    bool defined = true;
    fill(in, f, defined);
    std::uint8_t d[8];
    encode(f, d, profile);
    Frame out;
    const DecodeStatus st = decode(d, kDlc, out, profile);
    FUZZ_CHECK(st == DecodeStatus::Ok || (st == DecodeStatus::OutOfRange && !defined));
    if (st == DecodeStatus::Ok) {
      FUZZ_CHECK(out.counter == f.counter % 15);
      check_valves(out);
      std::uint8_t d2[8];
      encode(out, d2, profile);  // an encoded value is a fixed point of the codec
      for (int k = 0; k < 8; ++k) FUZZ_CHECK(d2[k] == d[k]);
    }
  }
  return 0;
}
