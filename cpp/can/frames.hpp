// The clutchctl CAN frames (can/clutchctl.dbc, docs/CAN.md): plain structs in SI units and a
// pure codec. encode/decode allocate nothing, throw nothing, read no clock and hold no state,
// so identical inputs give identical bytes. No OS dependency: the SocketCAN layer sits on top.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace clutchctl::can {

// ---- Identifiers -------------------------------------------------------------------------
// Standard 11-bit IDs; lower wins arbitration. The two 1 ms loop frames get the highest
// priorities, the 10 ms reference next, the diagnostic status and load estimate last.
constexpr std::uint32_t kSensorId = 0x100;        // sensor -> controller, 1 ms
constexpr std::uint32_t kValveCmdId = 0x101;      // controller -> valve driver, 1 ms
constexpr std::uint32_t kReferenceId = 0x110;     // transmission controller -> controller, 10 ms
constexpr std::uint32_t kStatusId = 0x180;        // controller -> bus, 10 ms
constexpr std::uint32_t kLoadEstimateId = 0x181;  // controller -> bus, 10 ms, controller IV only
constexpr std::uint32_t kSupervisorId = 0x182;    // controller -> bus, 10 ms, with the status

// E2E Data IDs: enter the CRC, never transmitted. They differ only in the low byte, so the
// CRC difference between any two of them is a non-zero constant: a frame received under the
// wrong CAN ID always fails its CRC (checked in tests/cpp/can).
constexpr std::uint16_t kSensorDataId = 0xC100;
constexpr std::uint16_t kValveCmdDataId = 0xC101;
constexpr std::uint16_t kReferenceDataId = 0xC110;
constexpr std::uint16_t kStatusDataId = 0xC180;
constexpr std::uint16_t kLoadEstimateDataId = 0xC181;
constexpr std::uint16_t kSupervisorDataId = 0xC182;

constexpr std::uint8_t kDlc = 8;  // every frame is a classic 8-byte frame

// ---- E2E (AUTOSAR profile 1 style) -------------------------------------------------------
// CRC-8 SAE J1850: poly 0x1D, init 0xFF, xor-out 0xFF, not reflected ("123456789" -> 0x4B).
// Genuine AUTOSAR P1 chains Crc_CalculateCRC8 so that init and xor-out are effectively 0x00
// (E2EProfile::AutosarP1 below); the layout (CRC in byte 0, counter in the low nibble of byte 1,
// Data ID low byte then high byte, then bytes 1..7) is profile 1's either way.
constexpr std::uint8_t kCrcPoly = 0x1D;
constexpr std::uint8_t kCrcInit = 0xFF;
constexpr std::uint8_t kCrcXorOut = 0xFF;

// Which CRC start and final XOR the E2E CRC uses. Clutchctl (the default, what every golden
// and recorded log holds): plain CRC-8 SAE J1850 over Data ID and data. AutosarP1: byte
// compatible with an AUTOSAR E2E profile 1 checker (E2E_P01, DataIDMode BOTH, CRC offset 0,
// counter offset 8): start 0x00, no final XOR (CRC-8/GSM-A, "123456789" -> 0x37). The bytes'
// positions are the same in both, so the DBC describes both.
enum class E2EProfile : std::uint8_t { Clutchctl = 0, AutosarP1 = 1 };
const char* to_string(E2EProfile p) noexcept;
struct CrcParams { std::uint8_t init, xor_out; };
constexpr CrcParams crc_params(E2EProfile p) noexcept {
  return p == E2EProfile::AutosarP1 ? CrcParams{0x00, 0x00} : CrcParams{kCrcInit, kCrcXorOut};
}

// The alive counter counts 0..14 and wraps; 15 is never sent (profile 1).
constexpr std::uint8_t kCounterMax = 14;
constexpr std::uint8_t kCounterInvalid = 15;

constexpr std::uint8_t next_counter(std::uint8_t c) noexcept {
  return c >= kCounterMax ? std::uint8_t{0} : static_cast<std::uint8_t>(c + 1);
}

namespace detail {
constexpr std::array<std::uint8_t, 256> make_crc_table() noexcept {
  std::array<std::uint8_t, 256> t{};
  for (unsigned i = 0; i < 256; ++i) {
    unsigned r = i;
    for (int b = 0; b < 8; ++b) r = (r & 0x80u) ? ((r << 1) ^ kCrcPoly) & 0xFFu : (r << 1) & 0xFFu;
    t[i] = static_cast<std::uint8_t>(r);
  }
  return t;
}
inline constexpr std::array<std::uint8_t, 256> kCrcTable = make_crc_table();
}  // namespace detail

// Raw CRC register update (no init, no xor-out), for chaining.
inline std::uint8_t crc8_j1850_update(std::uint8_t reg, const std::uint8_t* p, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) reg = detail::kCrcTable[static_cast<std::uint8_t>(reg ^ p[i])];
  return reg;
}
// Plain CRC-8 SAE J1850 of n bytes.
inline std::uint8_t crc8_j1850(const std::uint8_t* p, std::size_t n) noexcept {
  return static_cast<std::uint8_t>(crc8_j1850_update(kCrcInit, p, n) ^ kCrcXorOut);
}
// The E2E CRC of a frame: over the Data ID (low byte, then high byte: profile 1 "DATAID_BOTH")
// and data[1..7]; data[0] is the CRC itself and is not read.
std::uint8_t e2e_crc(std::uint16_t data_id, const std::uint8_t data[8],
                     E2EProfile profile = E2EProfile::Clutchctl) noexcept;

// Receiver side of the alive counter, profile 1 semantics. delta = (received - last) mod 15.
enum class CounterStatus : std::uint8_t {
  Initial = 0,        // first counter after reset: accepted, no reference to compare with
  Ok = 1,             // delta 1
  OkSomeLost = 2,     // delta 2..max_delta: accepted, delta - 1 frames lost
  Repeated = 3,       // delta 0: stale or duplicated frame, reject
  WrongSequence = 4,  // delta > max_delta: too many lost (or reordered), reject
  Invalid = 5,        // counter 15 or above
};
const char* to_string(CounterStatus s) noexcept;

// (received - last) mod 15 for valid counters; 0xFF if either is invalid.
std::uint8_t counter_delta(std::uint8_t last, std::uint8_t received) noexcept;
// Stateless check; max_delta is clamped to 1..14.
CounterStatus check_counter(std::uint8_t last, std::uint8_t received, std::uint8_t max_delta) noexcept;
constexpr bool counter_accepted(CounterStatus s) noexcept {
  return s == CounterStatus::Initial || s == CounterStatus::Ok || s == CounterStatus::OkSomeLost;
}

// Stateful receiver. An accepted or wrong-sequence counter becomes the new reference (so the
// stream resynchronises after a gap; whether to trust it again at once is the caller's
// policy); a repeated or invalid one leaves the reference as it was. Timeouts are not detected
// here: 15 or more lost frames alias, so the caller must also watch the arrival time.
class CounterTracker {
 public:
  explicit CounterTracker(std::uint8_t max_delta = 1) noexcept;
  CounterStatus update(std::uint8_t received) noexcept;
  void reset() noexcept { have_last_ = false; }
  std::uint8_t max_delta() const noexcept { return max_delta_; }
  std::uint8_t lost() const noexcept { return lost_; }  // frames lost before the latest accepted one

 private:
  std::uint8_t max_delta_;
  std::uint8_t last_ = 0;
  std::uint8_t lost_ = 0;
  bool have_last_ = false;
};

// ---- Enumerations carried on the bus ------------------------------------------------------
// Numerically equal to clutchctl::Law, OffReason and ControllerType (checked by the tests);
// defined here so that this library does not depend on the controller.
enum class LawCode : std::uint8_t { Off = 0, Local = 1, Global = 2 };
enum class OffReasonCode : std::uint8_t {
  None = 0, DeadBand = 1, NearZero = 2, BadReference = 3, BadPosition = 4, BadPressure = 5,
  BadVelocity = 6, Settling = 7, Holding = 8,
};
// Reference: 0 = keep the active controller. Status: 0 = unknown.
enum class TypeCode : std::uint8_t {
  Unspecified = 0, Local = 1, Global = 2, Combined = 3, Robust = 4, Pid = 5, Smc = 6,
};
// Numerically equal to clutchctl::RobustMode.
enum class RobustModeCode : std::uint8_t { Settle = 0, Move = 1, Pulse = 2, Hold = 3, Release = 4 };

// STS_FaultCode bits: faults seen since the previous status frame.
namespace fault {
constexpr std::uint16_t kSensorTimeout = 1u << 0;
constexpr std::uint16_t kSensorE2E = 1u << 1;  // a sensor frame was rejected (DLC, CRC, counter)
constexpr std::uint16_t kReferenceTimeout = 1u << 2;
constexpr std::uint16_t kReferenceE2E = 1u << 3;
constexpr std::uint16_t kBadPosition = 1u << 4;
constexpr std::uint16_t kBadPressure = 1u << 5;
constexpr std::uint16_t kBadReference = 1u << 6;
constexpr std::uint16_t kOverrun = 1u << 7;
constexpr std::uint16_t kCanErrorPassive = 1u << 8;
constexpr std::uint16_t kCanBusOff = 1u << 9;
constexpr std::uint16_t kTxFailed = 1u << 10;  // a valve command could not be queued
// Rationality monitors (docs/SAFETY.md): valid frames whose values the model cannot produce.
constexpr std::uint16_t kPositionRate = 1u << 11;       // a position step no force can make
constexpr std::uint16_t kPressureRate = 1u << 12;       // a pressure step no flow can make
constexpr std::uint16_t kPositionStuck = 1u << 13;      // position frozen while the air says it moved
constexpr std::uint16_t kPressureStuck = 1u << 14;      // pressure frozen while the air says it moved
constexpr std::uint16_t kModelInconsistent = 1u << 15;  // x3 = p V(x1) off the air balance / observer
struct Bit { std::uint8_t bit; const char* name; };
inline constexpr Bit kBits[] = {
    {0, "SensorTimeout"}, {1, "SensorE2E"},   {2, "ReferenceTimeout"}, {3, "ReferenceE2E"},
    {4, "BadPosition"},   {5, "BadPressure"}, {6, "BadReference"},     {7, "Overrun"},
    {8, "CanErrorPassive"}, {9, "CanBusOff"}, {10, "TxFailed"},
    {11, "PositionRate"}, {12, "PressureRate"}, {13, "PositionStuck"}, {14, "PressureStuck"},
    {15, "ModelInconsistent"}};
}  // namespace fault

// ---- Frames (SI units) ---------------------------------------------------------------------
// NaN travels as the signal's "Invalid" raw value and decodes back to NaN (status Ok: the
// frame is intact, the value is not; the controller refuses it). Finite out-of-range values
// and infinities saturate to the coded range, which is wider than the plausible range so a
// saturated value is still refused downstream. Counters are sent modulo 15.
struct SensorFrame {
  double x1_m = 0.0;        // piston position [m], coded -2..30.767 mm, 0.5 um
  double p_pa = 1.095e5;    // absolute chamber pressure [Pa], coded 0..20.9715 bar, 1 Pa
  std::uint8_t counter = 0;
};

// Supply and exhaust both open is never sent: encode sends both closed instead (the fail-safe
// state, as ValveTiming does) and decode rejects it.
struct ValveCmdFrame {
  bool supply = false;
  bool exhaust = false;
  std::uint8_t counter = 0;
};

struct ReferenceFrame {
  double x1_ref_m = 0.0;  // reference position [m], same coding as SensorFrame::x1_m
  bool enable = false;
  TypeCode type_request = TypeCode::Unspecified;
  std::uint8_t counter = 0;
};

// Enumerations and counts outside their field saturate to the field's all-ones value, which
// the decoder rejects where it is not a defined code, so garbage never aliases a valid code.
struct StatusFrame {
  LawCode law = LawCode::Off;
  bool enabled = false;
  bool timing_limited = false;
  OffReasonCode off_reason = OffReasonCode::None;
  TypeCode controller_type = TypeCode::Unspecified;
  std::uint16_t faults = 0;                // fault:: bits
  std::uint8_t overruns = 0;               // since start, saturating at 255
  double max_lateness_s = 0.0;             // [s], 5 us steps, saturating at 1275 us (NaN too)
  std::uint8_t sensor_rx_errors = 0;       // since the previous status frame, saturating at 15
  std::uint8_t reference_rx_errors = 0;    // since the previous status frame, saturating at 15
  std::uint8_t counter = 0;
};

// Controller IV's load estimate (controller/robust.hpp LoadEstimate) and its mode. Diagnostic
// only: the codings are fixed (the DBC is static), so an estimate outside them saturates.
struct LoadEstimateFrame {
  RobustModeCode mode = RobustModeCode::Settle;
  std::uint8_t updates = 0;  // rest points used, saturating at 15
  double Kl_n = 0.0;         // [N], coded 0..16368 N, 8 N
  double Ml_n_per_m = 0.0;   // [N/m], coded 0..102000 N/m, 200 N/m
  double Ll_per_m = 0.0;     // [1/m], coded 0..2040 1/m, 4 1/m
  double Fc_n = 0.0;         // [N], coded 0..508 N, 2 N
  double p_eq_std_pa = 0.0;  // [Pa], coded 0..50800 Pa, 200 Pa: saturated = not yet learned
  std::uint8_t counter = 0;
};

// SUP_Escalation bits: the supervisor's window monitors that hold now (docs/SAFETY.md, "E2E
// state machine" and "Escalation"); each one trips the safe state.
namespace escalation {
constexpr std::uint8_t kSensorWindow = 1u << 0;      // sensor E2E state machine Invalid
constexpr std::uint8_t kReferenceWindow = 1u << 1;   // reference E2E state machine Invalid
constexpr std::uint8_t kSensorSenders = 1u << 2;     // two senders on the sensor ID
constexpr std::uint8_t kReferenceSenders = 1u << 3;  // two senders on the reference ID
constexpr std::uint8_t kSensorLoss = 1u << 4;        // persistent sensor frame loss
constexpr std::uint8_t kReferenceLoss = 1u << 5;     // persistent reference frame loss
constexpr std::uint8_t kOverrun = 1u << 6;           // persistent loop overruns
constexpr std::uint8_t kBusTrouble = 1u << 7;        // repeated bus-off / error passive / failed sends: latched
struct Bit { std::uint8_t bit; const char* name; };
inline constexpr Bit kBits[] = {{0, "SensorWindow"},   {1, "ReferenceWindow"}, {2, "SensorSenders"},
                                {3, "ReferenceSenders"}, {4, "SensorLoss"},    {5, "ReferenceLoss"},
                                {6, "Overrun"},          {7, "BusTrouble"}};
}  // namespace escalation

// The supervisor's state, sent with every status frame: the E2E state machine of each received
// stream (0 NoData, 1 Init, 2 Valid, 3 Invalid: node/e2e.hpp E2EState) with its window counts,
// and the escalation monitors. Counts saturate at their field's maximum.
struct SupervisorFrame {
  std::uint8_t sensor_e2e_state = 0;
  std::uint8_t reference_e2e_state = 0;
  std::uint8_t escalation = 0;         // escalation:: bits present now
  std::uint8_t sensor_ok = 0;          // OK frames in the sensor window (0..63)
  std::uint8_t sensor_errors = 0;      // erroneous frames in it (0..63)
  std::uint8_t reference_ok = 0;
  std::uint8_t reference_errors = 0;
  std::uint8_t overrun_ticks = 0;      // ticks with an overrun in the escalation window (0..255)
  std::uint8_t sensor_lost = 0;        // sensor frames lost in the loss window (0..255)
  std::uint8_t counter = 0;
};

enum class DecodeStatus : std::uint8_t {
  Ok = 0,
  BadDlc = 1,      // dlc != 8
  BadCrc = 2,      // E2E CRC mismatch (corrupted, or sent under another ID)
  BadCounter = 3,  // counter 15
  OutOfRange = 4,  // CRC fine but a field holds an undefined code (e.g. both valves open)
};
const char* to_string(DecodeStatus s) noexcept;

// encode writes all 8 bytes (unused bits 0) including counter and CRC.
// decode checks, in order, dlc, CRC, counter, codes; on anything but Ok it writes the safe
// value to `out` (NaN measurements, valves closed, disabled, counter 15).
void encode(const SensorFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
void encode(const ValveCmdFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
void encode(const ReferenceFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
void encode(const StatusFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
void encode(const LoadEstimateFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
void encode(const SupervisorFrame& f, std::uint8_t data[8], E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, SensorFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, ValveCmdFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, ReferenceFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, StatusFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, LoadEstimateFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;
DecodeStatus decode(const std::uint8_t data[8], std::uint8_t dlc, SupervisorFrame& out,
                    E2EProfile profile = E2EProfile::Clutchctl) noexcept;

// ---- Layout: the codec's own constants, compared against the DBC by the tests --------------
// phys [DBC unit] = raw * scale + offset; SI = phys * unit_si. Intel byte order, start_bit is
// the LSB. The valid raw range is raw_min..raw_max; raw_invalid (if >= 0) means NaN.
struct SignalLayout {
  std::uint32_t frame_id;
  const char* name;
  std::uint8_t start_bit;
  std::uint8_t length;
  bool is_signed;
  double scale;
  double offset;
  std::uint32_t raw_min;
  std::uint32_t raw_max;
  std::int64_t raw_invalid;
  const char* unit;
  double unit_si;  // one DBC unit in SI: mm -> 1e-3 m, bar -> 1e5 Pa, us -> 1e-6 s
  constexpr double minimum() const noexcept { return raw_min * scale + offset; }
  constexpr double maximum() const noexcept { return raw_max * scale + offset; }
};

namespace sig {
inline constexpr SignalLayout kSnsCrc{kSensorId, "SNS_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kSnsCounter{kSensorId, "SNS_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kSnsPosition{kSensorId, "SNS_Position", 16, 16, false, 0.0005, -2.0, 0, 0xFFFE, 0xFFFF, "mm", 1e-3};
inline constexpr SignalLayout kSnsPressure{kSensorId, "SNS_Pressure", 32, 21, false, 0.00001, 0.0, 0, 0x1FFFFE, 0x1FFFFF, "bar", 1e5};

inline constexpr SignalLayout kVlvCrc{kValveCmdId, "VLV_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kVlvCounter{kValveCmdId, "VLV_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kVlvSupply{kValveCmdId, "VLV_Supply", 12, 1, false, 1, 0, 0, 1, -1, "", 1};
inline constexpr SignalLayout kVlvExhaust{kValveCmdId, "VLV_Exhaust", 13, 1, false, 1, 0, 0, 1, -1, "", 1};

inline constexpr SignalLayout kRefCrc{kReferenceId, "REF_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kRefCounter{kReferenceId, "REF_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kRefEnable{kReferenceId, "REF_Enable", 12, 1, false, 1, 0, 0, 1, -1, "", 1};
inline constexpr SignalLayout kRefType{kReferenceId, "REF_TypeRequest", 13, 3, false, 1, 0, 0, 6, -1, "", 1};
inline constexpr SignalLayout kRefPosition{kReferenceId, "REF_TargetPosition", 16, 16, false, 0.0005, -2.0, 0, 0xFFFE, 0xFFFF, "mm", 1e-3};

inline constexpr SignalLayout kStsCrc{kStatusId, "STS_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kStsCounter{kStatusId, "STS_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kStsLaw{kStatusId, "STS_ActiveLaw", 12, 2, false, 1, 0, 0, 2, -1, "", 1};
inline constexpr SignalLayout kStsEnabled{kStatusId, "STS_Enabled", 14, 1, false, 1, 0, 0, 1, -1, "", 1};
inline constexpr SignalLayout kStsTiming{kStatusId, "STS_TimingLimited", 15, 1, false, 1, 0, 0, 1, -1, "", 1};
inline constexpr SignalLayout kStsOffReason{kStatusId, "STS_OffReason", 16, 4, false, 1, 0, 0, 8, -1, "", 1};
inline constexpr SignalLayout kStsType{kStatusId, "STS_ControllerType", 20, 4, false, 1, 0, 0, 6, -1, "", 1};
inline constexpr SignalLayout kStsFaults{kStatusId, "STS_FaultCode", 24, 16, false, 1, 0, 0, 0xFFFF, -1, "", 1};
inline constexpr SignalLayout kStsOverruns{kStatusId, "STS_OverrunCount", 40, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kStsLateness{kStatusId, "STS_MaxLateness", 48, 8, false, 5, 0, 0, 255, -1, "us", 1e-6};
inline constexpr SignalLayout kStsSensorErr{kStatusId, "STS_SensorRxErrors", 56, 4, false, 1, 0, 0, 15, -1, "", 1};
inline constexpr SignalLayout kStsRefErr{kStatusId, "STS_ReferenceRxErrors", 60, 4, false, 1, 0, 0, 15, -1, "", 1};

inline constexpr SignalLayout kLdeCrc{kLoadEstimateId, "LDE_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kLdeCounter{kLoadEstimateId, "LDE_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kLdeUpdates{kLoadEstimateId, "LDE_Updates", 12, 4, false, 1, 0, 0, 15, -1, "", 1};
inline constexpr SignalLayout kLdeKl{kLoadEstimateId, "LDE_Kl", 16, 11, false, 8, 0, 0, 0x7FE, 0x7FF, "N", 1};
inline constexpr SignalLayout kLdeMl{kLoadEstimateId, "LDE_Ml", 27, 9, false, 200, 0, 0, 0x1FE, 0x1FF, "N/m", 1};
inline constexpr SignalLayout kLdeLl{kLoadEstimateId, "LDE_Ll", 36, 9, false, 4, 0, 0, 0x1FE, 0x1FF, "1/m", 1};
inline constexpr SignalLayout kLdeFc{kLoadEstimateId, "LDE_Fc", 45, 8, false, 2, 0, 0, 0xFE, 0xFF, "N", 1};
inline constexpr SignalLayout kLdePeqStd{kLoadEstimateId, "LDE_PeqStd", 53, 8, false, 0.002, 0, 0, 0xFE, 0xFF, "bar", 1e5};
inline constexpr SignalLayout kLdeMode{kLoadEstimateId, "LDE_Mode", 61, 3, false, 1, 0, 0, 4, -1, "", 1};

inline constexpr SignalLayout kSupCrc{kSupervisorId, "SUP_Crc", 0, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kSupCounter{kSupervisorId, "SUP_AliveCounter", 8, 4, false, 1, 0, 0, 14, -1, "", 1};
inline constexpr SignalLayout kSupSensorState{kSupervisorId, "SUP_SensorE2EState", 12, 2, false, 1, 0, 0, 3, -1, "", 1};
inline constexpr SignalLayout kSupRefState{kSupervisorId, "SUP_ReferenceE2EState", 14, 2, false, 1, 0, 0, 3, -1, "", 1};
inline constexpr SignalLayout kSupEscalation{kSupervisorId, "SUP_Escalation", 16, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kSupSensorOk{kSupervisorId, "SUP_SensorOkCount", 24, 6, false, 1, 0, 0, 63, -1, "", 1};
inline constexpr SignalLayout kSupSensorErr{kSupervisorId, "SUP_SensorErrorCount", 30, 6, false, 1, 0, 0, 63, -1, "", 1};
inline constexpr SignalLayout kSupRefOk{kSupervisorId, "SUP_ReferenceOkCount", 36, 6, false, 1, 0, 0, 63, -1, "", 1};
inline constexpr SignalLayout kSupRefErr{kSupervisorId, "SUP_ReferenceErrorCount", 42, 6, false, 1, 0, 0, 63, -1, "", 1};
inline constexpr SignalLayout kSupOverruns{kSupervisorId, "SUP_OverrunTicks", 48, 8, false, 1, 0, 0, 255, -1, "", 1};
inline constexpr SignalLayout kSupSensorLost{kSupervisorId, "SUP_SensorLost", 56, 8, false, 1, 0, 0, 255, -1, "", 1};
}  // namespace sig

inline constexpr SignalLayout kSignals[] = {
    sig::kSnsCrc, sig::kSnsCounter, sig::kSnsPosition, sig::kSnsPressure,
    sig::kVlvCrc, sig::kVlvCounter, sig::kVlvSupply, sig::kVlvExhaust,
    sig::kRefCrc, sig::kRefCounter, sig::kRefEnable, sig::kRefType, sig::kRefPosition,
    sig::kStsCrc, sig::kStsCounter, sig::kStsLaw, sig::kStsEnabled, sig::kStsTiming,
    sig::kStsOffReason, sig::kStsType, sig::kStsFaults, sig::kStsOverruns, sig::kStsLateness,
    sig::kStsSensorErr, sig::kStsRefErr,
    sig::kLdeCrc, sig::kLdeCounter, sig::kLdeUpdates, sig::kLdeKl, sig::kLdeMl, sig::kLdeLl,
    sig::kLdeFc, sig::kLdePeqStd, sig::kLdeMode,
    sig::kSupCrc, sig::kSupCounter, sig::kSupSensorState, sig::kSupRefState, sig::kSupEscalation,
    sig::kSupSensorOk, sig::kSupSensorErr, sig::kSupRefOk, sig::kSupRefErr, sig::kSupOverruns,
    sig::kSupSensorLost};

struct FrameLayout {
  std::uint32_t id;
  const char* name;
  std::uint16_t data_id;
  std::uint8_t dlc;
  double cycle_s;  // GenMsgCycleTime
  const char* sender;
};
inline constexpr FrameLayout kFrames[] = {
    {kSensorId, "ClutchSensor", kSensorDataId, kDlc, 1e-3, "CLUTCH_SENSOR"},
    {kValveCmdId, "ClutchValveCmd", kValveCmdDataId, kDlc, 1e-3, "CLUTCH_CTRL"},
    {kReferenceId, "ClutchReference", kReferenceDataId, kDlc, 10e-3, "TCU"},
    {kStatusId, "ClutchStatus", kStatusDataId, kDlc, 10e-3, "CLUTCH_CTRL"},
    {kLoadEstimateId, "ClutchLoadEstimate", kLoadEstimateDataId, kDlc, 10e-3, "CLUTCH_CTRL"},
    {kSupervisorId, "ClutchSupervisor", kSupervisorDataId, kDlc, 10e-3, "CLUTCH_CTRL"}};

}  // namespace clutchctl::can
