// The plant simulator node (clutch-plant): valve command frames in, the C++ plant advanced one
// period per tick, sensor frames out, so a bench can close the loop with clutchd over CAN.
// Pure like ControllerNode: times come in as arguments; real-time safe after construction.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>

#include "can/frames.hpp"
#include "plant/plant.hpp"
#include "node/node_common.hpp"

namespace clutchctl::node {

// At most this many periods (1 s at 1 ms) are integrated per tick: after a long stall (a
// suspended process, a debugger) the plant must not spin through millions of periods in one
// tick. The rest are skipped (counted): simulated time then lags real time by them.
constexpr int kMaxCatchUpPeriods = 1000;

// Faults the bench twin injects (docs/SAFETY.md, "Fault matrix"), scripted in plant time:
// clutch-plant --fault KIND@T[+D][:V] (parse_plant_fault). The valve faults act on the
// physical valves (whatever the command says), the supply fault on the supply line, the
// others on the sensor frames sent: a faulty sensor that still numbers and protects its
// frames, a corrupted bus, or a second sender.
enum class PlantFaultKind : std::uint8_t {
  SupplyStuckOpen, SupplyStuckClosed, ExhaustStuckOpen, ExhaustStuckClosed,
  SupplyLoss,                      // value: supply pressure [Pa abs]; NaN: P0 (vented)
  PositionFrozen, PressureFrozen,  // the reading sent stays at its value at the onset
  PositionJump, PressureJump,      // uniform over 0..x1_max / P0..PS, each frame
  PositionOffset, PressureOffset,  // value [m] / [Pa] added
  PositionNoise, PressureNoise,    // value [m] / [Pa]: Gaussian standard deviation added
  SensorSilent,                    // no sensor frame at all
  CrcError,                        // value: fraction of frames sent with a wrong CRC (NaN: 1),
                                   // evenly spaced (0.5: every other frame)
  CounterError,                    // value: fraction repeating the previous counter (NaN: 1), spaced
  ForgedSender,                    // a second sender: after each genuine frame, one with the
                                   // next counter and the reading frozen at the onset
  PositionDrift, PressureDrift,    // value [m/s] / [Pa/s]: value * (time since the onset) added
};
constexpr int kPlantFaultKinds = 19;
const char* to_string(PlantFaultKind k) noexcept;  // the --fault name, e.g. "supply-stuck-open"

struct PlantFault {
  PlantFaultKind kind = PlantFaultKind::SensorSilent;
  double start = 0.0;  // [s] plant time of the onset
  double duration = std::numeric_limits<double>::infinity();  // [s]
  double value = std::numeric_limits<double>::quiet_NaN();    // the kind's parameter, SI
  bool active(double t) const noexcept { return t >= start && t - start < duration; }
};

// The injected faults: a fixed-capacity list, so that copying a plant node (the loop's warm-up
// copies it every period) allocates nothing.
constexpr int kMaxPlantFaults = 32;
class PlantFaults {
 public:
  bool push_back(const PlantFault& f) noexcept {  // false when full
    if (n_ == kMaxPlantFaults) return false;
    f_[static_cast<std::size_t>(n_++)] = f;
    return true;
  }
  const PlantFault* begin() const noexcept { return f_.data(); }
  const PlantFault* end() const noexcept { return f_.data() + n_; }
  PlantFault& operator[](int i) noexcept { return f_[static_cast<std::size_t>(i)]; }
  int size() const noexcept { return n_; }
  bool empty() const noexcept { return n_ == 0; }

 private:
  std::array<PlantFault, kMaxPlantFaults> f_{};
  int n_ = 0;
};

// The unit of a kind's value at the command line (clutch-plant --fault, runtime/plant_fault.hpp)
// and its factor to SI; "" takes no value.
struct FaultValueUnit {
  const char* unit;
  double to_si;
  double lo, hi;  // accepted range, in the user's unit
};
FaultValueUnit fault_value_unit(PlantFaultKind k) noexcept;

struct PlantNodeConfig {
  PlantParams plant;
  CanIds ids;
  // A valve driver drops its outputs when commands stop; so does the simulated one: a command
  // older than this [s] counts as both closed.
  double valve_timeout = 5e-3;
  int valve_max_delta = 3;  // counter jumps accepted (delta - 1 frames lost), 1..14
  can::E2EProfile e2e_profile = can::E2EProfile::Clutchctl;  // the CRC variant, as the controller's
  PlantFaults faults;              // injected faults (none by default)
  std::uint64_t fault_seed = 1;    // the faults' own generator (rates, jumps, noise)

  std::string validate() const;
};

struct PlantNodeStats {
  std::uint64_t ticks = 0;      // sensor frames produced
  std::uint64_t periods = 0;    // plant periods simulated
  std::uint64_t cmd_accepted = 0, cmd_rejected = 0;
  std::uint64_t stale_periods = 0;  // periods simulated with the valves dropped (no fresh command)
  std::uint64_t skipped_periods = 0;  // periods asked for beyond kMaxCatchUpPeriods per tick
  std::uint64_t sensor_suppressed = 0;  // sensor frames not sent (SensorSilent)
  std::uint64_t sensor_corrupted = 0;   // sensor frames sent with an injected fault
  std::uint64_t forged_sent = 0;        // frames of the second sender (ForgedSender)
  // SecOC (with a key only): commands authenticated, and the ones refused (also in cmd_rejected).
  std::uint64_t secoc_authenticated = 0, secoc_refused = 0;
};

class PlantNode {
 public:
  explicit PlantNode(const PlantNodeConfig& cfg);  // throws std::invalid_argument
  // With SecOC (docs/SAFETY.md): valve commands count only with a valid authentication frame,
  // and every sensor frame gets one (take_auth). As ControllerNode's SecOC constructor.
  PlantNode(const PlantNodeConfig& cfg, can::secoc::Mac& mac, std::uint64_t freshness_start,
            std::uint64_t reference);

  RxResult on_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                    std::int64_t now_ns) noexcept;
  // Advances the plant by `periods` periods (0 on the first tick: nothing to integrate yet;
  // more than 1 after the loop missed deadlines, so simulated time keeps up with real time;
  // at most kMaxCatchUpPeriods, the rest counted in skipped_periods) with the valve command
  // in force, then samples the sensors into a frame (with the injected faults in force).
  TxFrame tick(std::int64_t now_ns, int periods = 1) noexcept;
  // With SecOC: the authentication frame of the latest tick's sensor frame, once (send it
  // right after that frame); false without SecOC, or if the MAC failed.
  bool take_auth(TxFrame& out) noexcept;
  // Whether the frame of the latest tick is to be sent (not while SensorSilent holds).
  bool sensor_sent() const noexcept { return sent_; }
  // The second sender's frame after the latest tick's (ForgedSender): true and `f` set.
  bool forged_frame(TxFrame& f) const noexcept;
  // With SecOC: the second sender's authentication frame after its frame (a wrong MAC: it has no key).
  bool forged_auth(TxFrame& f) const noexcept;

  const Plant& plant() const noexcept { return plant_; }
  // A plant that changes while it runs (plant/change_schedule.hpp), as `simulate` takes it.
  void set_changes(const ChangeSchedule& s) { plant_.set_changes(s); }
  ValveCommand command() const noexcept { return cmd_; }     // latest accepted command
  const PlantNodeStats& stats() const noexcept { return stats_; }
  const PlantNodeConfig& config() const noexcept { return cfg_; }

 private:
  PlantNodeConfig cfg_;
  Plant plant_;
  can::CounterTracker counter_;
  ValveCommand cmd_{};
  std::int64_t cmd_ns_ = 0;
  bool have_cmd_ = false;
  std::int64_t timeout_ns_;
  // The commands accepted since the previous tick with their receive times (a stall of the
  // loop catches up on them in order), and the one in force at the previous tick.
  struct Timed {
    ValveCommand cmd;
    std::int64_t at;
    bool have;
  };
  static constexpr int kCmdLog = 64;  // the loop reads at most 64 frames per period
  Timed log_[kCmdLog] = {};
  int log_n_ = 0;
  Timed in_force_{ValveCommand{}, 0, false};
  std::uint8_t counter_out_ = 0;
  PlantNodeStats stats_;
  can::secoc::Mac* mac_ = nullptr;
  can::secoc::Receiver secoc_rx_;
  can::secoc::Sender secoc_tx_;
  TxFrame auth_{}, forged_auth_{};
  bool has_auth_ = false;

  RxResult take_command(const std::uint8_t d[8], std::uint8_t dlc, std::int64_t now_ns) noexcept;
  // Fault injection state.
  void apply_valve_faults(ValveCommand& u) noexcept;
  void apply_sensor_faults(can::SensorFrame& f) noexcept;
  bool fault_on(PlantFaultKind k, const PlantFault*& f) const noexcept;
  static bool spaced(double& acc, double rate) noexcept;
  double crc_acc_ = 0.0, counter_acc_ = 0.0;  // spaced(): the fraction of a frame owed
  Rng fault_rng_;                      // jumps and noise
  double time_ = 0.0;                  // plant time of the latest tick [s]
  can::SensorFrame genuine_{};         // the reading before the sensor faults, latest tick
  // Per kind: whether it held on the previous tick (the onset edge), and the genuine reading
  // of the tick before its onset (what a frozen or forged reading repeats).
  bool was_on_[kPlantFaultKinds] = {};
  double onset_x1_[kPlantFaultKinds] = {}, onset_p_[kPlantFaultKinds] = {};
  bool sent_ = true;
  bool forged_ = false;
  TxFrame forged_frame_{};
  std::uint8_t prev_counter_ = can::kCounterInvalid;
};

}  // namespace clutchctl::node
