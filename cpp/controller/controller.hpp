// The deterministic 1 ms controller tick: controllers I (local), II (global) and III (dual
// mode) of Langjord & Johansen (2011) with the paper's practical rules. No OS, no clock, no CAN.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <variant>

#include "controller/baselines.hpp"
#include "controller/laws.hpp"
#include "controller/robust.hpp"
#include "controller/valve_timing.hpp"
#include "controller/velocity_filter.hpp"
#include "model/actuator.hpp"

namespace clutchctl {

// I, II, III of the paper; IV: ours (controller/robust.hpp); PID, SMC: baselines
// (controller/baselines.hpp).
enum class ControllerType : std::uint8_t { Local = 1, Global = 2, Combined = 3, Robust = 4, Pid = 5, Smc = 6 };
enum class Law : std::uint8_t { Off = 0, Local = 1, Global = 2 };
// The law behind a tick's command. Controller IV: Global while it moves to a target's air,
// Local for its fine pulses (the dual-mode roles).
enum class OffReason : std::uint8_t {
  None = 0,
  DeadBand = 1,      // |x~1| below the dead band (0.4 mm)
  NearZero = 2,      // piston at the rest stop and the law asks to exhaust
  BadReference = 3,  // reference non-finite or outside [0, x1_max]
  BadPosition = 4,   // position measurement non-finite or outside its plausible range
  BadPressure = 5,   // pressure measurement non-finite or outside its plausible range
  BadVelocity = 6,   // a supplied velocity measurement is non-finite or implausible
  Settling = 7,      // controller IV: waiting for the piston to come to rest
  Holding = 8,       // controller IV: at rest within its tolerance of the target
};
const char* to_string(OffReason r) noexcept;
const char* to_string(Law l) noexcept;

// The one table of ControllerType's names: the paper's numeral and a word. clutchd's
// `controller` key and the C API take either exactly; Python (clutchctl.params, through
// _core.controller_type_names) also any case and the enum's number 1-6.
struct ControllerTypeName {
  const char* paper;
  const char* word;
  ControllerType type;
};
inline constexpr ControllerTypeName kControllerTypeNames[] = {
    {"I", "local", ControllerType::Local},         {"II", "global", ControllerType::Global},
    {"III", "combined", ControllerType::Combined}, {"IV", "robust", ControllerType::Robust},
    {"PID", "pid", ControllerType::Pid},           {"SMC", "smc", ControllerType::Smc},
};
// The numeral or the word, exactly: true and `out`; else false.
bool parse_controller_type(const char* name, ControllerType& out) noexcept;
// The accepted names for an error message: "\"I\", ... or \"SMC\" (or \"local\", ..., \"smc\")".
const std::string& controller_type_choices();

// The velocity filter's double pole [rad/s]: "coincident poles in -40 rad/s" (Section IV).
constexpr double kFilterPole = 40.0;
// Valveset II's valves "only can open once in every 20 ms" [s] (Section IV).
constexpr double kValveset2MinOpenInterval = 20e-3;

// Described (units, limits) by for_each_field.
struct ControllerParams {
  ActuatorModel model;
  ControllerType type = ControllerType::Combined;
  Gains gains;
  double eps = 9.7e-7;
  double dead_band = 0.4e-3;
  // No exhaust while x1 < near_zero: on the rest stop venting cannot move the piston, it only
  // wastes the air the next step needs (and the constant-flow model would go below ambient).
  // Below the dead band, so that a return to 0 ends at the dead band first (with a narrower dead
  // band, a return to 0 ends at near_zero).
  double near_zero = 0.2e-3;
  double filter_pole = kFilterPole;
  double period = 1e-3;
  ValveTimingParams timing;
  RobustParams robust;
  PidParams pid;
  SmcParams smc;
  // Plausible measurement ranges; outside them a tick refuses and closes both valves.
  double x1_meas_min = -1e-3;
  double x1_meas_max = 26e-3;
  double p_meas_min = 0.2e5;
  double p_meas_max = 15e5;
  double x2_meas_max = 5.0;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = ControllerParams;
    fn(plain("model", "the controller's model of the plant (may differ from it)"), &S::model);
    fn(range("type", "", 1.0, 6.0,
             "the controller: I (local), II (global), III (dual mode), IV (robust) or a baseline", 0,
             "local (I), global (II), combined (III), robust (IV), pid or smc"),
       &S::type);
    fn(plain("gains", "tuning of the laws I and II"), &S::gains);
    // dead_band, near_zero: at most 5 mm, 25 times the paper's 0.2 mm requirement (1e308 ran
    // with the valves always closed, 10 mm off).
    fn(range("eps", "J^2", 0.0, 1e3, "controller III: the local law inside V1 <= eps"), &S::eps);
    fn(range("dead_band", "m", 0.0, 5e-3, "valves closed while |x1 - x1*| is below"), &S::dead_band);
    fn(range("near_zero", "m", 0.0, 5e-3, "no exhaust while x1 is below (the rest stop)"), &S::near_zero);
    fn(range("filter_pole", "rad/s", 0.0, 1e7, "velocity filter double pole (below pi / period)",
             FieldInfo::kMinOpen),
       &S::filter_pole);
    // Tick counts of the valve limits must fit in 64 bits; no ECU ticks faster than 1 us.
    fn(range("period", "s", 1e-6, 1.0, "tick period"), &S::period);
    fn(plain("timing", "valve opening limits"), &S::timing);
    // Checked by validate() only for their controller type.
    fn(plain("robust", "controller IV only", FieldInfo::kCheckedByParent), &S::robust);
    fn(plain("pid", "baseline PID only", FieldInfo::kCheckedByParent), &S::pid);
    fn(plain("smc", "baseline SMC only", FieldInfo::kCheckedByParent), &S::smc);
    // Plausibility limits far beyond any actuator are no limits at all (1e308 m passes every
    // sample): positions within 0.1 m (four times the 25 mm stroke of the presets), pressures
    // up to 100 bar, velocities up to 100 m/s.
    constexpr double kX1 = 0.1, kP = 1e7, kX2 = 100.0;
    fn(range("x1_meas_min", "m", -kX1, kX1, "plausible position, low (below x1_meas_max, V(x1) >= 0.1 V0)"),
       &S::x1_meas_min);
    fn(range("x1_meas_max", "m", -kX1, kX1, "plausible position, high"), &S::x1_meas_max);
    fn(range("p_meas_min", "Pa", 0.0, kP, "plausible absolute pressure, low (below p_meas_max)"),
       &S::p_meas_min);
    fn(range("p_meas_max", "Pa", 0.0, kP, "plausible absolute pressure, high", FieldInfo::kMinOpen),
       &S::p_meas_max);
    fn(range("x2_meas_max", "m/s", 0.0, kX2, "plausible |velocity|, when measured"), &S::x2_meas_max);
  }

  std::string validate() const;
};

// Appendix A presets. Throws std::invalid_argument for a valveset other than 1 or 2.
ControllerParams valveset_controller(int valveset, ControllerType type = ControllerType::Combined);

struct ControllerInput {
  double x1 = 0.0;      // measured position [m]
  double p = 1.095e5;   // measured absolute chamber pressure [Pa]
  double x1_ref = 0.0;  // reference position [m]
  double x2 = 0.0;      // measured velocity [m/s], used only when has_x2
  bool has_x2 = false;  // full-state studies: use x2 instead of the filter estimate
};

inline constexpr double kNaNOut = std::numeric_limits<double>::quiet_NaN();

struct ControllerOutput {
  ValveCommand cmd;
  Law law = Law::Off;
  OffReason reason = OffReason::None;
  bool timing_limited = false;  // the valve timing limits changed the law's command
  int w_law = 0;                // the law's command before dead band and timing (+1/0/-1)
  double x2_hat = 0.0;          // velocity used [m/s]
  double x3 = 0.0;              // p V(x1) [J]
  double x3_err = 0.0;          // x3 - x3* [J]
  double z1 = 0.0, z2 = 0.0, z3 = 0.0;
  double V1 = 0.0, V2 = 0.0, s = 0.0;
  // Controller IV (NaN / 0 for the others): its mode and its load estimate.
  RobustMode mode = RobustMode::Settle;
  double Kl_hat = kNaNOut, Ml_hat = kNaNOut, Ll_hat = kNaNOut, Fc_hat = kNaNOut;  // [N], [N/m], [1/m], [N]
  double p_eq_std = kNaNOut;  // std of the equilibrium pressure estimate at the reference [Pa]
  double valve_gain_supply = kNaNOut, valve_gain_exhaust = kNaNOut;  // rated-flow corrections
  int load_updates = 0;
};

// Controllers I, II, III: the paper's laws are pure functions (laws.hpp); their only state is
// the terms of the last reference, a cache (NaN at first: no x1* compares equal bitwise to it).
struct PaperLawsCore {
  ReferenceTerms ref{kNaNOut, kNaNOut, kNaNOut, kNaNOut};
  void reset() noexcept {}   // a cache of the reference: nothing to forget
  void refuse() noexcept {}
};

// The state of the one law a Controller runs, by its type: I/II/III, IV, PID or SMC.
using ControllerCore = std::variant<PaperLawsCore, RobustCore, PidCore, SmcCore>;

class Controller {
 public:
  // Throws std::invalid_argument with the validate() message (configure time).
  explicit Controller(const ControllerParams& p);

  // One period. Real-time safe: no allocation, no locks, no throw; bit-identical outputs for
  // identical input sequences. A refused input closes both valves and leaves the filter as is.
  ControllerOutput step(const ControllerInput& in) noexcept;

  void reset() noexcept;
  const ControllerParams& params() const noexcept { return p_; }
  // Calibration between ticks (node/xcp.hpp): only fields step() reads from params() on every
  // tick may differ from the current ones (the caller refuses the others, and validates); the
  // cached reference terms are dropped so that the next tick recomputes them.
  void retune(const ControllerParams& p) noexcept {
    p_ = p;
    if (auto* c = std::get_if<PaperLawsCore>(&core_)) c->ref = ReferenceTerms{kNaNOut, kNaNOut, kNaNOut, kNaNOut};
  }
  // Controller IV's load estimate (p_std at x1_ref), and a saved one to start from
  // (RobustCore::set_load). Real-time safe; for the other types an empty estimate (all 0)
  // and no effect.
  LoadEstimate load_estimate(double x1_ref) const noexcept;
  void set_load_estimate(const LoadEstimate& L) noexcept;
  // The state of `live`, a controller of the same parameters, without its parameters (the
  // loop's warm-up: ControllerNode::mirror). Real-time safe: no heap member to copy.
  void mirror(const Controller& live) noexcept;

 private:
  static constexpr int kMaxMissed = 2;  // refused samples the filter may bridge
  ControllerParams p_;
  VelocityFilter filter_;
  ValveTiming timing_;
  int missed_ = 0;  // consecutive refused measurements
  ControllerCore core_;
  ControllerOutput step_paper(PaperLawsCore& c, const ControllerInput& in, double x2_hat) noexcept;
  ControllerOutput step_robust(RobustCore& c, const ControllerInput& in, double x2_hat) noexcept;
  ControllerOutput step_baseline(const ControllerInput& in, double x2_hat) noexcept;
  void refuse_law() noexcept;  // a refused period, for the laws with their own state
};

}  // namespace clutchctl
