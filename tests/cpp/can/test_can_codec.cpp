// The CAN codec: golden bytes (computed independently with cantools and a bitwise CRC from
// the spec, so the layout is pinned even without Python), round trips, saturation, E2E error
// detection, counter semantics, enum equality with the controller, and no allocation.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>

#include "../check.hpp"
#include "can/frames.hpp"
#include "controller/controller.hpp"

using namespace clutchctl::can;

// Counts heap allocations, so that the real-time path can be shown to allocate nothing.
#include "../alloc_counter.hpp"

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool bytes_eq(const std::uint8_t* a, const char* hex) {
  for (int i = 0; i < 8; ++i) {
    const unsigned v = static_cast<unsigned>(std::strtoul(std::string(hex + 2 * i, 2).c_str(), nullptr, 16));
    if (a[i] != v) return false;
  }
  return true;
}

// Independent bitwise CRC from the spec, to cross-check the table-driven one.
std::uint8_t crc_bitwise(const std::uint8_t* p, std::size_t n, std::uint8_t reg) {
  for (std::size_t i = 0; i < n; ++i) {
    reg = static_cast<std::uint8_t>(reg ^ p[i]);
    for (int b = 0; b < 8; ++b)
      reg = static_cast<std::uint8_t>((reg & 0x80) ? (reg << 1) ^ 0x1D : reg << 1);
  }
  return reg;
}

// Deterministic pseudo random bytes (xorshift).
struct Rng {
  std::uint64_t s = 0x9E3779B97F4A7C15ull;
  std::uint64_t next() { s ^= s << 13; s ^= s >> 7; s ^= s << 17; return s; }
  double uniform(double a, double b) { return a + (b - a) * static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

}  // namespace

TEST_CASE("crc8_j1850 matches the catalogue check value and a bitwise implementation") {
  const std::uint8_t msg[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
  CHECK(crc8_j1850(msg, sizeof msg) == 0x4B);  // CRC-8/SAE-J1850 check value
  CHECK(crc8_j1850(msg, 0) == 0x00);           // init ^ xorout
  Rng r;
  std::uint8_t buf[16];
  for (int k = 0; k < 1000; ++k) {
    const std::size_t n = r.next() % 17;
    for (std::size_t i = 0; i < n; ++i) buf[i] = static_cast<std::uint8_t>(r.next());
    CHECK(crc8_j1850(buf, n) == static_cast<std::uint8_t>(crc_bitwise(buf, n, 0xFF) ^ 0xFF));
  }
  // e2e_crc = CRC over (id low, id high, data[1..7]); data[0] is ignored.
  std::uint8_t d[8] = {0xAA, 1, 2, 3, 4, 5, 6, 7};
  const std::uint8_t seq[9] = {0x00, 0xC1, 1, 2, 3, 4, 5, 6, 7};
  CHECK(e2e_crc(0xC100, d) == crc8_j1850(seq, 9));
  d[0] = 0x55;
  CHECK(e2e_crc(0xC100, d) == crc8_j1850(seq, 9));
}

TEST_CASE("golden frames (from cantools + spec CRC)") {
  std::uint8_t d[8];
  encode(SensorFrame{12.3456e-3, 654321.0, 7}, d);
  CHECK(bytes_eq(d, "6c071370f1fb0900"));
  encode(ValveCmdFrame{true, false, 14}, d);
  CHECK(bytes_eq(d, "1c1e000000000000"));
  encode(ReferenceFrame{25e-3, true, TypeCode::Combined, 3}, d);
  CHECK(bytes_eq(d, "7a73f0d200000000"));
  StatusFrame s;
  s.law = LawCode::Global;
  s.enabled = true;
  s.controller_type = TypeCode::Combined;
  s.faults = 0x0421;
  s.overruns = 17;
  s.max_lateness_s = 135e-6;
  s.sensor_rx_errors = 2;
  s.reference_rx_errors = 15;
  s.counter = 9;
  encode(s, d);
  CHECK(bytes_eq(d, "3e69302104111bf2"));
}

TEST_CASE("sensor round trip within half a resolution step") {
  Rng r;
  for (int k = 0; k < 5000; ++k) {
    SensorFrame in{r.uniform(-2e-3, 30.767e-3), r.uniform(0.0, 20.9715e5), static_cast<std::uint8_t>(k % 15)};
    std::uint8_t d[8];
    encode(in, d);
    SensorFrame out;
    CHECK(decode(d, 8, out) == DecodeStatus::Ok);
    CHECK_CLOSE(out.x1_m, in.x1_m, 0.0, 0.25e-6 + 1e-12);
    CHECK_CLOSE(out.p_pa, in.p_pa, 0.0, 0.5 + 1e-6);
    CHECK(out.counter == in.counter);
  }
}

TEST_CASE("sensor: NaN is the invalid marker, out of range saturates outside the plausible range") {
  std::uint8_t d[8];
  SensorFrame out;
  encode(SensorFrame{kNaN, kNaN, 1}, d);
  CHECK(d[2] == 0xFF && d[3] == 0xFF);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(std::isnan(out.x1_m) && std::isnan(out.p_pa));
  const struct { double x, p, x_want, p_want; } cases[] = {
      {1.0, 1e9, 30.767e-3, 20.9715e5},   // above: the coded maximum, not the marker
      {kInf, kInf, 30.767e-3, 20.9715e5},
      {-1.0, -5.0, -2e-3, 0.0},
      {-kInf, -kInf, -2e-3, 0.0}};
  for (const auto& c : cases) {
    encode(SensorFrame{c.x, c.p, 0}, d);
    CHECK(decode(d, 8, out) == DecodeStatus::Ok);
    CHECK_CLOSE(out.x1_m, c.x_want, 0.0, 1e-12);
    CHECK_CLOSE(out.p_pa, c.p_want, 0.0, 1e-6);
  }
  // A saturated value stays outside the controller's plausible range, so it is refused there.
  const clutchctl::ControllerParams cp;
  CHECK(-2e-3 < cp.x1_meas_min && 30.767e-3 > cp.x1_meas_max);
  CHECK(0.0 < cp.p_meas_min && 20.9715e5 > cp.p_meas_max);
}

TEST_CASE("rounding is to nearest, ties to even (as cantools)") {
  // Values whose (phys - offset) / scale lands exactly on k + 0.5 must go to the even count.
  std::uint8_t d[8];
  int ties = 0;
  for (int k = 0; k < 2000; ++k) {
    const double p_pa = k + 0.5;  // 1 Pa steps
    const double r = (p_pa / sig::kSnsPressure.unit_si - sig::kSnsPressure.offset) / sig::kSnsPressure.scale;
    encode(SensorFrame{0.0, p_pa, 0}, d);
    const unsigned raw = d[4] | (d[5] << 8) | ((d[6] & 0x1F) << 16);
    if (r - std::floor(r) == 0.5) {
      ++ties;
      CHECK(raw % 2 == 0);
    }
    CHECK(std::fabs(raw - r) <= 0.5);
  }
  CHECK(ties > 100);
}

TEST_CASE("valve command: every combination, both-open is never sent nor accepted") {
  std::uint8_t d[8];
  ValveCmdFrame out;
  for (int c = 0; c < 15; ++c)
    for (int m = 0; m < 3; ++m) {
      const ValveCmdFrame in{m == 1, m == 2, static_cast<std::uint8_t>(c)};
      encode(in, d);
      CHECK(decode(d, 8, out) == DecodeStatus::Ok);
      CHECK(out.supply == in.supply && out.exhaust == in.exhaust && out.counter == in.counter);
    }
  encode(ValveCmdFrame{true, true, 4}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(!out.supply && !out.exhaust);
  // A both-open frame with a correct CRC (a faulty sender) is rejected, valves closed.
  d[1] = static_cast<std::uint8_t>(d[1] | 0x30);
  d[0] = e2e_crc(kValveCmdDataId, d);
  out.supply = true;
  CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  CHECK(!out.supply && !out.exhaust && out.counter == kCounterInvalid);
}

TEST_CASE("reference round trip, NaN and saturation") {
  Rng r;
  std::uint8_t d[8];
  ReferenceFrame out;
  for (int k = 0; k < 3000; ++k) {
    const ReferenceFrame in{r.uniform(0.0, 25e-3), (k & 1) != 0, static_cast<TypeCode>(k % 7),
                            static_cast<std::uint8_t>(k % 15)};
    encode(in, d);
    CHECK(decode(d, 8, out) == DecodeStatus::Ok);
    CHECK_CLOSE(out.x1_ref_m, in.x1_ref_m, 0.0, 0.25e-6 + 1e-12);
    CHECK(out.enable == in.enable && out.type_request == in.type_request && out.counter == in.counter);
  }
  encode(ReferenceFrame{kNaN, true, TypeCode::Local, 0}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok && std::isnan(out.x1_ref_m));
  encode(ReferenceFrame{-0.1, true, TypeCode::Local, 0}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK_CLOSE(out.x1_ref_m, -2e-3, 0.0, 1e-12);  // refused by the controller (below 0)
  // An undefined request saturates to 7 and is rejected.
  encode(ReferenceFrame{5e-3, true, static_cast<TypeCode>(9), 0}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  CHECK(!out.enable && out.type_request == TypeCode::Unspecified);
}

TEST_CASE("status round trip, saturation of counts and codes") {
  Rng r;
  std::uint8_t d[8];
  StatusFrame out;
  for (int k = 0; k < 3000; ++k) {
    StatusFrame in;
    in.law = static_cast<LawCode>(k % 3);
    in.enabled = (k & 1) != 0;
    in.timing_limited = (k & 2) != 0;
    in.off_reason = static_cast<OffReasonCode>(k % 9);
    in.controller_type = static_cast<TypeCode>(k % 7);
    in.faults = static_cast<std::uint16_t>(r.next());
    in.overruns = static_cast<std::uint8_t>(r.next());
    in.max_lateness_s = r.uniform(0.0, 1275e-6);
    in.sensor_rx_errors = static_cast<std::uint8_t>(r.next() % 16);
    in.reference_rx_errors = static_cast<std::uint8_t>(r.next() % 16);
    in.counter = static_cast<std::uint8_t>(k % 15);
    encode(in, d);
    CHECK(decode(d, 8, out) == DecodeStatus::Ok);
    CHECK(out.law == in.law && out.enabled == in.enabled && out.timing_limited == in.timing_limited);
    CHECK(out.off_reason == in.off_reason && out.controller_type == in.controller_type);
    CHECK(out.faults == in.faults && out.overruns == in.overruns && out.counter == in.counter);
    CHECK(out.sensor_rx_errors == in.sensor_rx_errors && out.reference_rx_errors == in.reference_rx_errors);
    CHECK_CLOSE(out.max_lateness_s, in.max_lateness_s, 0.0, 2.5e-6 + 1e-12);
  }
  StatusFrame s;
  s.sensor_rx_errors = 200;
  s.max_lateness_s = 1.0;
  encode(s, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(out.sensor_rx_errors == 15);
  CHECK_CLOSE(out.max_lateness_s, 1275e-6, 0.0, 1e-12);
  s.max_lateness_s = kNaN;  // unknown lateness reports the worst case
  encode(s, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK_CLOSE(out.max_lateness_s, 1275e-6, 0.0, 1e-12);
  // Undefined codes saturate to the field's all-ones value and are rejected, not aliased.
  s = StatusFrame{};
  s.law = static_cast<LawCode>(7);
  encode(s, d);
  CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  s = StatusFrame{};
  s.off_reason = static_cast<OffReasonCode>(9);
  encode(s, d);
  CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  for (int t : {7, 15, 200}) {
    s = StatusFrame{};
    s.controller_type = static_cast<TypeCode>(t);
    encode(s, d);
    CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  }
}

TEST_CASE("load estimate round trip within half a step, saturation, NaN, bad mode") {
  Rng r;
  std::uint8_t d[8];
  LoadEstimateFrame out;
  for (int k = 0; k < 3000; ++k) {
    LoadEstimateFrame in;
    in.mode = static_cast<RobustModeCode>(k % 5);
    in.updates = static_cast<std::uint8_t>(k % 16);
    in.Kl_n = r.uniform(0.0, 16368.0);
    in.Ml_n_per_m = r.uniform(0.0, 102000.0);
    in.Ll_per_m = r.uniform(0.0, 2040.0);
    in.Fc_n = r.uniform(0.0, 508.0);
    in.p_eq_std_pa = r.uniform(0.0, 50800.0);
    in.counter = static_cast<std::uint8_t>(k % 15);
    encode(in, d);
    CHECK(decode(d, 8, out) == DecodeStatus::Ok);
    CHECK(out.mode == in.mode && out.updates == in.updates && out.counter == in.counter);
    CHECK_CLOSE(out.Kl_n, in.Kl_n, 0.0, 4.0 + 1e-9);
    CHECK_CLOSE(out.Ml_n_per_m, in.Ml_n_per_m, 0.0, 100.0 + 1e-9);
    CHECK_CLOSE(out.Ll_per_m, in.Ll_per_m, 0.0, 2.0 + 1e-9);
    CHECK_CLOSE(out.Fc_n, in.Fc_n, 0.0, 1.0 + 1e-9);
    CHECK_CLOSE(out.p_eq_std_pa, in.p_eq_std_pa, 0.0, 100.0 + 1e-6);
  }
  LoadEstimateFrame big{RobustModeCode::Hold, 200, 1e9, kInf, 1e9, 1e9, 1e9, 3};
  encode(big, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(out.updates == 15 && out.mode == RobustModeCode::Hold);
  CHECK_CLOSE(out.Kl_n, 16368.0, 0.0, 1e-9);
  CHECK_CLOSE(out.p_eq_std_pa, 50800.0, 0.0, 1e-6);
  encode(LoadEstimateFrame{RobustModeCode::Move, 1, kNaN, kNaN, kNaN, kNaN, kNaN, 3}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(std::isnan(out.Kl_n) && std::isnan(out.Ml_n_per_m) && std::isnan(out.Ll_per_m) &&
        std::isnan(out.Fc_n) && std::isnan(out.p_eq_std_pa));
  encode(LoadEstimateFrame{static_cast<RobustModeCode>(5), 1, 4000.0, 2e4, 500.0, 10.0, 1e3, 3}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::OutOfRange);
  CHECK(out.counter == kCounterInvalid && std::isnan(out.Kl_n));
}

TEST_CASE("decode order: dlc, then CRC, then counter; failures give the safe value") {
  std::uint8_t d[8];
  SensorFrame out;
  encode(SensorFrame{5e-3, 3e5, 3}, d);
  for (std::uint8_t dlc = 0; dlc <= 15; ++dlc)
    CHECK((decode(d, dlc, out) == DecodeStatus::Ok) == (dlc == 8));
  CHECK(decode(d, 7, out) == DecodeStatus::BadDlc && std::isnan(out.x1_m) && std::isnan(out.p_pa));
  // Counter 15 with a correct CRC.
  d[1] = static_cast<std::uint8_t>(d[1] | 0x0F);
  d[0] = e2e_crc(kSensorDataId, d);
  CHECK(decode(d, 8, out) == DecodeStatus::BadCounter && out.counter == kCounterInvalid);
  // Counters are sent modulo 15, so 15 is never produced.
  encode(SensorFrame{5e-3, 3e5, 15}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok && out.counter == 0);
  encode(SensorFrame{5e-3, 3e5, 255}, d);
  CHECK(decode(d, 8, out) == DecodeStatus::Ok && out.counter == 255 % 15);
  // Stuck-at frames are never accepted.
  std::uint8_t zeros[8] = {}, ones[8];
  std::memset(ones, 0xFF, 8);
  ValveCmdFrame v;
  ReferenceFrame rf;
  StatusFrame st;
  CHECK(decode(zeros, 8, out) == DecodeStatus::BadCrc);
  CHECK(decode(zeros, 8, v) == DecodeStatus::BadCrc);
  CHECK(decode(zeros, 8, rf) == DecodeStatus::BadCrc);
  CHECK(decode(zeros, 8, st) == DecodeStatus::BadCrc);
  CHECK(decode(ones, 8, out) != DecodeStatus::Ok);
  CHECK(decode(ones, 8, v) != DecodeStatus::Ok);
  CHECK(decode(ones, 8, rf) != DecodeStatus::Ok);
  CHECK(decode(ones, 8, st) != DecodeStatus::Ok);
}

TEST_CASE("E2E CRC: every 1- and 2-bit error detected; 3-bit: the documented 198 of 41664 not") {
  std::uint8_t d[8];
  encode(SensorFrame{12.3456e-3, 654321.0, 7}, d);
  SensorFrame out;
  long undetected1 = 0, undetected2 = 0, undetected3 = 0, total3 = 0;
  std::uint8_t e[8];
  auto flip = [&](int i) { e[i / 8] = static_cast<std::uint8_t>(e[i / 8] ^ (1u << (i % 8))); };
  for (int i = 0; i < 64; ++i) {
    std::memcpy(e, d, 8);
    flip(i);
    undetected1 += e2e_crc(kSensorDataId, e) == e[0];
    for (int j = i + 1; j < 64; ++j) {
      flip(j);
      undetected2 += e2e_crc(kSensorDataId, e) == e[0];
      for (int k = j + 1; k < 64; ++k) {
        flip(k);
        ++total3;
        undetected3 += e2e_crc(kSensorDataId, e) == e[0];
        flip(k);
      }
      flip(j);
    }
  }
  CHECK(undetected1 == 0);
  CHECK(undetected2 == 0);
  CHECK(total3 == 41664);
  CHECK(undetected3 == 198);  // Hamming distance 3 at this length: see docs/CAN.md
  (void)decode(d, 8, out);
}

TEST_CASE("E2E Data ID: a frame read as another frame type always fails the CRC") {
  Rng r;
  const std::uint16_t ids[] = {kSensorDataId, kValveCmdDataId, kReferenceDataId, kStatusDataId,
                               kLoadEstimateDataId};
  for (int k = 0; k < 2000; ++k) {
    std::uint8_t d[8];
    for (auto& b : d) b = static_cast<std::uint8_t>(r.next());
    for (std::uint16_t a : ids)
      for (std::uint16_t b : ids)
        if (a != b) CHECK(e2e_crc(a, d) != e2e_crc(b, d));
  }
  std::uint8_t d[8];
  encode(SensorFrame{1e-3, 2e5, 0}, d);
  ValveCmdFrame v;
  ReferenceFrame rf;
  StatusFrame st;
  LoadEstimateFrame le;
  CHECK(decode(d, 8, v) == DecodeStatus::BadCrc);
  CHECK(decode(d, 8, rf) == DecodeStatus::BadCrc);
  CHECK(decode(d, 8, st) == DecodeStatus::BadCrc);
  CHECK(decode(d, 8, le) == DecodeStatus::BadCrc);
}

TEST_CASE("counter: profile 1 semantics") {
  CHECK(next_counter(0) == 1 && next_counter(13) == 14 && next_counter(14) == 0);
  CHECK(counter_delta(14, 0) == 1 && counter_delta(3, 3) == 0 && counter_delta(5, 4) == 14);
  CHECK(counter_delta(15, 0) == 0xFF);
  CHECK(check_counter(14, 0, 1) == CounterStatus::Ok);
  CHECK(check_counter(4, 4, 1) == CounterStatus::Repeated);
  CHECK(check_counter(4, 6, 1) == CounterStatus::WrongSequence);
  CHECK(check_counter(4, 6, 2) == CounterStatus::OkSomeLost);
  CHECK(check_counter(13, 2, 4) == CounterStatus::OkSomeLost);  // 13 -> 14, 0, 1, 2
  CHECK(check_counter(13, 3, 4) == CounterStatus::WrongSequence);
  CHECK(check_counter(4, 15, 1) == CounterStatus::Invalid);
  CHECK(check_counter(4, 3, 0) == CounterStatus::WrongSequence);  // max_delta clamped to 1
  CHECK(check_counter(4, 3, 200) == CounterStatus::OkSomeLost);   // clamped to 14

  CounterTracker t(3);
  CHECK(t.update(15) == CounterStatus::Invalid);
  CHECK(t.update(9) == CounterStatus::Initial);
  CHECK(t.update(10) == CounterStatus::Ok && t.lost() == 0);
  CHECK(t.update(10) == CounterStatus::Repeated);
  CHECK(t.update(13) == CounterStatus::OkSomeLost && t.lost() == 2);
  CHECK(t.update(6) == CounterStatus::WrongSequence);  // delta 8: resynchronise on it
  CHECK(t.update(7) == CounterStatus::Ok);
  t.reset();
  CHECK(t.update(2) == CounterStatus::Initial);
  // A stream from a conforming sender is always Ok.
  CounterTracker u(1);
  std::uint8_t c = 0;
  CHECK(u.update(c) == CounterStatus::Initial);
  for (int k = 0; k < 100; ++k) CHECK(u.update(c = next_counter(c)) == CounterStatus::Ok);
}

TEST_CASE("counter: lost() is the frames missing before the latest accepted counter; a first counter has none") {
  // The first counter after construction or reset() has nothing before it that could be lost:
  // lost() is 0 there, whatever the tracker counted before the reset.
  CounterTracker t(4);
  CHECK(t.update(3) == CounterStatus::Initial && t.lost() == 0);
  CHECK(t.update(6) == CounterStatus::OkSomeLost && t.lost() == 2);  // 4 and 5 missing
  t.reset();
  CHECK(t.update(9) == CounterStatus::Initial && t.lost() == 0);  // not the 2 of before the reset
  CHECK(t.update(10) == CounterStatus::Ok && t.lost() == 0);
  // 10 -> 2 is a delta of 7 (mod 15), past max_delta 4: a resynchronisation, not 6 frames lost.
  CHECK(t.update(2) == CounterStatus::WrongSequence && t.lost() == 0);
  CHECK(t.update(4) == CounterStatus::OkSomeLost && t.lost() == 1);  // 3 missing
  CHECK(t.update(4) == CounterStatus::Repeated && t.lost() == 1);    // a repeat changes nothing
}

TEST_CASE("bus codes equal the controller's enums") {
  using clutchctl::ControllerType;
  using clutchctl::Law;
  using clutchctl::OffReason;
  CHECK(int(LawCode::Off) == int(Law::Off) && int(LawCode::Local) == int(Law::Local) &&
        int(LawCode::Global) == int(Law::Global));
  CHECK(int(OffReasonCode::None) == int(OffReason::None));
  CHECK(int(OffReasonCode::DeadBand) == int(OffReason::DeadBand));
  CHECK(int(OffReasonCode::NearZero) == int(OffReason::NearZero));
  CHECK(int(OffReasonCode::BadReference) == int(OffReason::BadReference));
  CHECK(int(OffReasonCode::BadPosition) == int(OffReason::BadPosition));
  CHECK(int(OffReasonCode::BadPressure) == int(OffReason::BadPressure));
  CHECK(int(OffReasonCode::BadVelocity) == int(OffReason::BadVelocity));
  CHECK(int(OffReasonCode::Settling) == int(OffReason::Settling));
  CHECK(int(OffReasonCode::Holding) == int(OffReason::Holding));
  CHECK(sig::kStsOffReason.raw_max == int(OffReason::Holding));
  CHECK(int(TypeCode::Local) == int(ControllerType::Local));
  CHECK(int(TypeCode::Global) == int(ControllerType::Global));
  CHECK(int(TypeCode::Combined) == int(ControllerType::Combined));
  CHECK(int(TypeCode::Robust) == int(ControllerType::Robust));
  CHECK(int(TypeCode::Pid) == int(ControllerType::Pid));
  CHECK(int(TypeCode::Smc) == int(ControllerType::Smc));
  CHECK(sig::kStsType.raw_max == int(ControllerType::Smc) && sig::kRefType.raw_max == int(ControllerType::Smc));
  using clutchctl::RobustMode;
  CHECK(int(RobustModeCode::Settle) == int(RobustMode::Settle) && int(RobustModeCode::Move) == int(RobustMode::Move) &&
        int(RobustModeCode::Pulse) == int(RobustMode::Pulse) && int(RobustModeCode::Hold) == int(RobustMode::Hold) &&
        int(RobustModeCode::Release) == int(RobustMode::Release));
  CHECK(sig::kLdeMode.raw_max == int(RobustMode::Release));
}

TEST_CASE("layout tables are consistent") {
  for (const SignalLayout& s : kSignals) {
    CHECK(s.raw_max <= (s.length == 32 ? 0xFFFFFFFFu : (1u << s.length) - 1u));
    CHECK(s.raw_invalid < 0 || (s.raw_invalid > s.raw_max && s.raw_invalid < (std::int64_t{1} << s.length)));
    bool known = false;
    for (const FrameLayout& f : kFrames) known = known || f.id == s.frame_id;
    CHECK(known);
  }
  // No two signals of a frame overlap.
  for (const FrameLayout& f : kFrames) {
    std::uint64_t used = 0;
    for (const SignalLayout& s : kSignals) {
      if (s.frame_id != f.id) continue;
      const std::uint64_t m = ((std::uint64_t{1} << s.length) - 1u) << s.start_bit;
      CHECK((used & m) == 0);
      used |= m;
    }
  }
}

TEST_CASE("the allocation counter counts") {
  const long before = alloc_counter::count();
  int* volatile p = new int(3);  // volatile: the pair must not be elided
  delete p;
  CHECK(alloc_counter::count() - before == 1);
}

TEST_CASE("encode and decode allocate nothing and are deterministic") {
  std::uint8_t d[8], d2[8];
  SensorFrame so;
  ValveCmdFrame vo;
  ReferenceFrame ro;
  StatusFrame sto;
  StatusFrame st;
  st.max_lateness_s = 40e-6;
  LoadEstimateFrame le{RobustModeCode::Pulse, 3, 4100.0, 21000.0, 480.0, 25.0, 900.0, 0}, leo;
  bool same = true;
  int ok = 0;
  const long before = alloc_counter::count();
  for (int k = 0; k < 10000; ++k) {
    const SensorFrame s{1e-3 * (k % 25), 1e5 + k, static_cast<std::uint8_t>(k % 15)};
    encode(s, d);
    encode(s, d2);
    same = same && std::memcmp(d, d2, 8) == 0;
    ok += decode(d, 8, so) == DecodeStatus::Ok;
    encode(ValveCmdFrame{(k & 1) != 0, false, 0}, d);
    ok += decode(d, 8, vo) == DecodeStatus::Ok;
    encode(ReferenceFrame{1e-3, true, TypeCode::Combined, 0}, d);
    ok += decode(d, 8, ro) == DecodeStatus::Ok;
    encode(st, d);
    ok += decode(d, 8, sto) == DecodeStatus::Ok;
    le.counter = static_cast<std::uint8_t>(k % 15);
    encode(le, d);
    ok += decode(d, 8, leo) == DecodeStatus::Ok;
  }
  const long after = alloc_counter::count();
  CHECK(after == before);
  CHECK(same);
  CHECK(ok == 50000);
}

TEST_MAIN()

TEST_CASE("supervisor frame: round trip; a refused frame gives the zero frame, counter invalid") {
  std::uint8_t d[8];
  const SupervisorFrame in{2, 1, 0x05, 40, 5, 33, 7, 200, 9, 4};
  encode(in, d);
  SupervisorFrame out{};
  CHECK(decode(d, 8, out) == DecodeStatus::Ok);
  CHECK(out.sensor_e2e_state == 2 && out.reference_e2e_state == 1 && out.escalation == 0x05);
  CHECK(out.sensor_ok == 40 && out.sensor_errors == 5 && out.reference_ok == 33 && out.reference_errors == 7);
  CHECK(out.overrun_ticks == 200 && out.sensor_lost == 9 && out.counter == 4);
  // A refused frame keeps nothing of the frame decoded into `out` before it: a reader of a
  // failed frame gets "nothing known", never the last good frame's states and counts.
  for (const std::uint8_t dlc : {std::uint8_t{8}, std::uint8_t{7}}) {
    std::uint8_t bad[8];
    std::memcpy(bad, d, 8);
    bad[3] ^= 0x01;  // one bit: the CRC fails (and with dlc 7 the length first)
    SupervisorFrame o = out;
    CHECK(decode(bad, dlc, o) == (dlc == 8 ? DecodeStatus::BadCrc : DecodeStatus::BadDlc));
    CHECK(o.sensor_e2e_state == 0 && o.reference_e2e_state == 0 && o.escalation == 0);
    CHECK(o.sensor_ok == 0 && o.sensor_errors == 0 && o.reference_ok == 0 && o.reference_errors == 0);
    CHECK(o.overrun_ticks == 0 && o.sensor_lost == 0 && o.counter == kCounterInvalid);
  }
}
