#include "can/frames.hpp"

#include <cmath>
#include <limits>

namespace clutchctl::can {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The bit helpers below know only unsigned fields.
constexpr bool all_unsigned() noexcept {
  for (const SignalLayout& s : kSignals)
    if (s.is_signed) return false;
  return true;
}
static_assert(all_unsigned(), "add sign extension to get() before adding a signed signal");

constexpr bool fits_in_frame() noexcept {
  for (const SignalLayout& s : kSignals)
    if (s.length == 0 || s.length > 32 || s.start_bit + s.length > 64) return false;
  return true;
}
static_assert(fits_in_frame(), "every signal must lie within the 8 bytes");

constexpr std::uint64_t mask(const SignalLayout& s) noexcept {
  return (std::uint64_t{1} << s.length) - 1u;
}

std::uint64_t load(const std::uint8_t d[8]) noexcept {
  std::uint64_t bits = 0;
  for (int i = 0; i < 8; ++i) bits |= std::uint64_t{d[i]} << (8 * i);
  return bits;
}

void store(std::uint64_t bits, std::uint8_t d[8]) noexcept {
  for (int i = 0; i < 8; ++i) d[i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

void put(std::uint64_t& bits, const SignalLayout& s, std::uint64_t raw) noexcept {
  bits |= (raw & mask(s)) << s.start_bit;
}

std::uint64_t get(std::uint64_t bits, const SignalLayout& s) noexcept {
  return (bits >> s.start_bit) & mask(s);
}

// Integers saturate to the field width, never wrap, so that an out-of-range code stays
// recognisably out of range.
std::uint64_t sat_field(const SignalLayout& s, std::uint64_t v) noexcept {
  return v > mask(s) ? mask(s) : v;
}

// Ties to even, as Python's round() which cantools uses, independent of the FP rounding mode.
double round_half_even(double v) noexcept {
  const double f = std::floor(v);
  const double d = v - f;  // exact
  if (d > 0.5) return f + 1.0;
  if (d < 0.5) return f;
  return std::fmod(f, 2.0) == 0.0 ? f : f + 1.0;
}

// SI value -> raw count. Same arithmetic as cantools (phys - offset) / scale, so that
// in-range values give identical bytes; then saturation to raw_min..raw_max.
std::uint64_t phys_to_raw(const SignalLayout& s, double si) noexcept {
  if (std::isnan(si))
    return s.raw_invalid >= 0 ? static_cast<std::uint64_t>(s.raw_invalid) : s.raw_max;
  const double r = (si / s.unit_si - s.offset) / s.scale;
  if (!(r > static_cast<double>(s.raw_min))) return s.raw_min;
  if (!(r < static_cast<double>(s.raw_max))) return s.raw_max;
  return static_cast<std::uint64_t>(round_half_even(r));
}

double raw_to_phys(const SignalLayout& s, std::uint64_t raw) noexcept {
  if (s.raw_invalid >= 0 && raw == static_cast<std::uint64_t>(s.raw_invalid)) return kNaN;
  return (static_cast<double>(raw) * s.scale + s.offset) * s.unit_si;
}

// Header: counter in bits 8..11; CRC in byte 0 after the payload is in place.
void finish(std::uint64_t bits, const SignalLayout& counter_sig, std::uint8_t counter,
            std::uint16_t data_id, std::uint8_t d[8], E2EProfile profile) noexcept {
  put(bits, counter_sig, counter % (kCounterMax + 1u));
  store(bits, d);
  d[0] = e2e_crc(data_id, d, profile);
}

DecodeStatus check(const std::uint8_t d[8], std::uint8_t dlc, std::uint16_t data_id,
                   const SignalLayout& counter_sig, std::uint64_t& bits, E2EProfile profile) noexcept {
  if (dlc != kDlc) return DecodeStatus::BadDlc;
  if (e2e_crc(data_id, d, profile) != d[0]) return DecodeStatus::BadCrc;
  bits = load(d);
  if (get(bits, counter_sig) > kCounterMax) return DecodeStatus::BadCounter;
  return DecodeStatus::Ok;
}

std::uint8_t u8(std::uint64_t v) noexcept { return static_cast<std::uint8_t>(v); }

}  // namespace

std::uint8_t e2e_crc(std::uint16_t data_id, const std::uint8_t data[8], E2EProfile profile) noexcept {
  const CrcParams c = crc_params(profile);
  const std::uint8_t id[2] = {static_cast<std::uint8_t>(data_id & 0xFFu),
                              static_cast<std::uint8_t>(data_id >> 8)};
  std::uint8_t reg = crc8_j1850_update(c.init, id, 2);
  reg = crc8_j1850_update(reg, data + 1, 7);
  return static_cast<std::uint8_t>(reg ^ c.xor_out);
}

const char* to_string(E2EProfile p) noexcept {
  return p == E2EProfile::AutosarP1 ? "autosar_p1" : "clutchctl";
}

// ---- counters ----------------------------------------------------------------------------

std::uint8_t counter_delta(std::uint8_t last, std::uint8_t received) noexcept {
  if (last > kCounterMax || received > kCounterMax) return 0xFF;
  return static_cast<std::uint8_t>((received + (kCounterMax + 1u) - last) % (kCounterMax + 1u));
}

CounterStatus check_counter(std::uint8_t last, std::uint8_t received, std::uint8_t max_delta) noexcept {
  if (received > kCounterMax || last > kCounterMax) return CounterStatus::Invalid;
  const std::uint8_t md = max_delta < 1 ? std::uint8_t{1} : (max_delta > kCounterMax ? kCounterMax : max_delta);
  const std::uint8_t d = counter_delta(last, received);
  if (d == 0) return CounterStatus::Repeated;
  if (d == 1) return CounterStatus::Ok;
  if (d <= md) return CounterStatus::OkSomeLost;
  return CounterStatus::WrongSequence;
}

CounterTracker::CounterTracker(std::uint8_t max_delta) noexcept
    : max_delta_(max_delta < 1 ? std::uint8_t{1} : (max_delta > kCounterMax ? kCounterMax : max_delta)) {}

CounterStatus CounterTracker::update(std::uint8_t received) noexcept {
  if (received > kCounterMax) return CounterStatus::Invalid;
  if (!have_last_) {
    have_last_ = true;
    last_ = received;
    lost_ = 0;
    return CounterStatus::Initial;
  }
  const CounterStatus s = check_counter(last_, received, max_delta_);
  if (s == CounterStatus::Repeated) return s;
  lost_ = s == CounterStatus::WrongSequence ? std::uint8_t{0}
                                            : static_cast<std::uint8_t>(counter_delta(last_, received) - 1);
  last_ = received;
  return s;
}

const char* to_string(CounterStatus s) noexcept {
  switch (s) {
    case CounterStatus::Initial: return "initial";
    case CounterStatus::Ok: return "ok";
    case CounterStatus::OkSomeLost: return "ok_some_lost";
    case CounterStatus::Repeated: return "repeated";
    case CounterStatus::WrongSequence: return "wrong_sequence";
    case CounterStatus::Invalid: return "invalid";
  }
  return "?";
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::Ok: return "ok";
    case DecodeStatus::BadDlc: return "bad_dlc";
    case DecodeStatus::BadCrc: return "bad_crc";
    case DecodeStatus::BadCounter: return "bad_counter";
    case DecodeStatus::OutOfRange: return "out_of_range";
  }
  return "?";
}

// ---- sensor ------------------------------------------------------------------------------

void encode(const SensorFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  put(bits, sig::kSnsPosition, phys_to_raw(sig::kSnsPosition, f.x1_m));
  put(bits, sig::kSnsPressure, phys_to_raw(sig::kSnsPressure, f.p_pa));
  finish(bits, sig::kSnsCounter, f.counter, kSensorDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, SensorFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  const DecodeStatus st = check(d, dlc, kSensorDataId, sig::kSnsCounter, bits, profile);
  if (st != DecodeStatus::Ok) {
    out = SensorFrame{kNaN, kNaN, kCounterInvalid};
    return st;
  }
  out.x1_m = raw_to_phys(sig::kSnsPosition, get(bits, sig::kSnsPosition));
  out.p_pa = raw_to_phys(sig::kSnsPressure, get(bits, sig::kSnsPressure));
  out.counter = u8(get(bits, sig::kSnsCounter));
  return DecodeStatus::Ok;
}

// ---- valve command -----------------------------------------------------------------------

void encode(const ValveCmdFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  const bool both = f.supply && f.exhaust;  // never both: fail safe to both closed
  std::uint64_t bits = 0;
  put(bits, sig::kVlvSupply, f.supply && !both);
  put(bits, sig::kVlvExhaust, f.exhaust && !both);
  finish(bits, sig::kVlvCounter, f.counter, kValveCmdDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, ValveCmdFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  DecodeStatus st = check(d, dlc, kValveCmdDataId, sig::kVlvCounter, bits, profile);
  const bool supply = get(bits, sig::kVlvSupply) != 0, exhaust = get(bits, sig::kVlvExhaust) != 0;
  if (st == DecodeStatus::Ok && supply && exhaust) st = DecodeStatus::OutOfRange;
  if (st != DecodeStatus::Ok) {
    out = ValveCmdFrame{false, false, kCounterInvalid};
    return st;
  }
  out.supply = supply;
  out.exhaust = exhaust;
  out.counter = u8(get(bits, sig::kVlvCounter));
  return DecodeStatus::Ok;
}

// ---- reference ---------------------------------------------------------------------------

void encode(const ReferenceFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  put(bits, sig::kRefEnable, f.enable);
  put(bits, sig::kRefType, sat_field(sig::kRefType, static_cast<std::uint8_t>(f.type_request)));
  put(bits, sig::kRefPosition, phys_to_raw(sig::kRefPosition, f.x1_ref_m));
  finish(bits, sig::kRefCounter, f.counter, kReferenceDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, ReferenceFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  DecodeStatus st = check(d, dlc, kReferenceDataId, sig::kRefCounter, bits, profile);
  if (st == DecodeStatus::Ok && get(bits, sig::kRefType) > sig::kRefType.raw_max) st = DecodeStatus::OutOfRange;
  if (st != DecodeStatus::Ok) {
    out = ReferenceFrame{kNaN, false, TypeCode::Unspecified, kCounterInvalid};
    return st;
  }
  out.x1_ref_m = raw_to_phys(sig::kRefPosition, get(bits, sig::kRefPosition));
  out.enable = get(bits, sig::kRefEnable) != 0;
  out.type_request = static_cast<TypeCode>(get(bits, sig::kRefType));
  out.counter = u8(get(bits, sig::kRefCounter));
  return DecodeStatus::Ok;
}

// ---- status ------------------------------------------------------------------------------

void encode(const StatusFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  put(bits, sig::kStsLaw, sat_field(sig::kStsLaw, static_cast<std::uint8_t>(f.law)));
  put(bits, sig::kStsEnabled, f.enabled);
  put(bits, sig::kStsTiming, f.timing_limited);
  put(bits, sig::kStsOffReason, sat_field(sig::kStsOffReason, static_cast<std::uint8_t>(f.off_reason)));
  put(bits, sig::kStsType, sat_field(sig::kStsType, static_cast<std::uint8_t>(f.controller_type)));
  put(bits, sig::kStsFaults, f.faults);
  put(bits, sig::kStsOverruns, f.overruns);
  put(bits, sig::kStsLateness, phys_to_raw(sig::kStsLateness, f.max_lateness_s));
  put(bits, sig::kStsSensorErr, sat_field(sig::kStsSensorErr, f.sensor_rx_errors));
  put(bits, sig::kStsRefErr, sat_field(sig::kStsRefErr, f.reference_rx_errors));
  finish(bits, sig::kStsCounter, f.counter, kStatusDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, StatusFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  DecodeStatus st = check(d, dlc, kStatusDataId, sig::kStsCounter, bits, profile);
  if (st == DecodeStatus::Ok && (get(bits, sig::kStsLaw) > sig::kStsLaw.raw_max ||
                                 get(bits, sig::kStsOffReason) > sig::kStsOffReason.raw_max ||
                                 get(bits, sig::kStsType) > sig::kStsType.raw_max))
    st = DecodeStatus::OutOfRange;
  if (st != DecodeStatus::Ok) {
    out = StatusFrame{};
    out.counter = kCounterInvalid;
    return st;
  }
  out.law = static_cast<LawCode>(get(bits, sig::kStsLaw));
  out.enabled = get(bits, sig::kStsEnabled) != 0;
  out.timing_limited = get(bits, sig::kStsTiming) != 0;
  out.off_reason = static_cast<OffReasonCode>(get(bits, sig::kStsOffReason));
  out.controller_type = static_cast<TypeCode>(get(bits, sig::kStsType));
  out.faults = static_cast<std::uint16_t>(get(bits, sig::kStsFaults));
  out.overruns = u8(get(bits, sig::kStsOverruns));
  out.max_lateness_s = raw_to_phys(sig::kStsLateness, get(bits, sig::kStsLateness));
  out.sensor_rx_errors = u8(get(bits, sig::kStsSensorErr));
  out.reference_rx_errors = u8(get(bits, sig::kStsRefErr));
  out.counter = u8(get(bits, sig::kStsCounter));
  return DecodeStatus::Ok;
}

// ---- load estimate -----------------------------------------------------------------------

void encode(const LoadEstimateFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  put(bits, sig::kLdeUpdates, sat_field(sig::kLdeUpdates, f.updates));
  put(bits, sig::kLdeKl, phys_to_raw(sig::kLdeKl, f.Kl_n));
  put(bits, sig::kLdeMl, phys_to_raw(sig::kLdeMl, f.Ml_n_per_m));
  put(bits, sig::kLdeLl, phys_to_raw(sig::kLdeLl, f.Ll_per_m));
  put(bits, sig::kLdeFc, phys_to_raw(sig::kLdeFc, f.Fc_n));
  put(bits, sig::kLdePeqStd, phys_to_raw(sig::kLdePeqStd, f.p_eq_std_pa));
  put(bits, sig::kLdeMode, sat_field(sig::kLdeMode, static_cast<std::uint8_t>(f.mode)));
  finish(bits, sig::kLdeCounter, f.counter, kLoadEstimateDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, LoadEstimateFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  DecodeStatus st = check(d, dlc, kLoadEstimateDataId, sig::kLdeCounter, bits, profile);
  if (st == DecodeStatus::Ok && get(bits, sig::kLdeMode) > sig::kLdeMode.raw_max) st = DecodeStatus::OutOfRange;
  if (st != DecodeStatus::Ok) {
    out = LoadEstimateFrame{RobustModeCode::Settle, 0, kNaN, kNaN, kNaN, kNaN, kNaN, kCounterInvalid};
    return st;
  }
  out.mode = static_cast<RobustModeCode>(get(bits, sig::kLdeMode));
  out.updates = u8(get(bits, sig::kLdeUpdates));
  out.Kl_n = raw_to_phys(sig::kLdeKl, get(bits, sig::kLdeKl));
  out.Ml_n_per_m = raw_to_phys(sig::kLdeMl, get(bits, sig::kLdeMl));
  out.Ll_per_m = raw_to_phys(sig::kLdeLl, get(bits, sig::kLdeLl));
  out.Fc_n = raw_to_phys(sig::kLdeFc, get(bits, sig::kLdeFc));
  out.p_eq_std_pa = raw_to_phys(sig::kLdePeqStd, get(bits, sig::kLdePeqStd));
  out.counter = u8(get(bits, sig::kLdeCounter));
  return DecodeStatus::Ok;
}

// ---- supervisor --------------------------------------------------------------------------

void encode(const SupervisorFrame& f, std::uint8_t d[8], E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  put(bits, sig::kSupSensorState, f.sensor_e2e_state);
  put(bits, sig::kSupRefState, f.reference_e2e_state);
  put(bits, sig::kSupEscalation, sat_field(sig::kSupEscalation, f.escalation));
  put(bits, sig::kSupSensorOk, sat_field(sig::kSupSensorOk, f.sensor_ok));
  put(bits, sig::kSupSensorErr, sat_field(sig::kSupSensorErr, f.sensor_errors));
  put(bits, sig::kSupRefOk, sat_field(sig::kSupRefOk, f.reference_ok));
  put(bits, sig::kSupRefErr, sat_field(sig::kSupRefErr, f.reference_errors));
  put(bits, sig::kSupOverruns, f.overrun_ticks);
  put(bits, sig::kSupSensorLost, f.sensor_lost);
  finish(bits, sig::kSupCounter, f.counter, kSupervisorDataId, d, profile);
}

DecodeStatus decode(const std::uint8_t d[8], std::uint8_t dlc, SupervisorFrame& out, E2EProfile profile) noexcept {
  std::uint64_t bits = 0;
  DecodeStatus st = check(d, dlc, kSupervisorDataId, sig::kSupCounter, bits, profile);
  if (st == DecodeStatus::Ok && get(bits, sig::kSupEscalation) > sig::kSupEscalation.raw_max)
    st = DecodeStatus::OutOfRange;
  if (st != DecodeStatus::Ok) {
    out = SupervisorFrame{};
    out.counter = kCounterInvalid;
    return st;
  }
  out.sensor_e2e_state = u8(get(bits, sig::kSupSensorState));
  out.reference_e2e_state = u8(get(bits, sig::kSupRefState));
  out.escalation = u8(get(bits, sig::kSupEscalation));
  out.sensor_ok = u8(get(bits, sig::kSupSensorOk));
  out.sensor_errors = u8(get(bits, sig::kSupSensorErr));
  out.reference_ok = u8(get(bits, sig::kSupRefOk));
  out.reference_errors = u8(get(bits, sig::kSupRefErr));
  out.overrun_ticks = u8(get(bits, sig::kSupOverruns));
  out.sensor_lost = u8(get(bits, sig::kSupSensorLost));
  out.counter = u8(get(bits, sig::kSupCounter));
  return DecodeStatus::Ok;
}

}  // namespace clutchctl::can
