#include "controller/controller.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace clutchctl {

const char* to_string(OffReason r) noexcept {
  switch (r) {
    case OffReason::None: return "none";
    case OffReason::DeadBand: return "dead_band";
    case OffReason::NearZero: return "near_zero";
    case OffReason::BadReference: return "bad_reference";
    case OffReason::BadPosition: return "bad_position";
    case OffReason::BadPressure: return "bad_pressure";
    case OffReason::BadVelocity: return "bad_velocity";
    case OffReason::Settling: return "settling";
    case OffReason::Holding: return "holding";
  }
  return "unknown";
}

const char* to_string(Law l) noexcept {
  switch (l) {
    case Law::Off: return "off";
    case Law::Local: return "local";
    case Law::Global: return "global";
  }
  return "unknown";
}

bool parse_controller_type(const char* name, ControllerType& out) noexcept {
  for (const ControllerTypeName& t : kControllerTypeNames)
    if (std::strcmp(name, t.paper) == 0 || std::strcmp(name, t.word) == 0) {
      out = t.type;
      return true;
    }
  return false;
}

const std::string& controller_type_choices() {
  static const std::string text = [] {
    constexpr std::size_t n = sizeof kControllerTypeNames / sizeof kControllerTypeNames[0];
    std::string paper, word;
    for (std::size_t i = 0; i < n; ++i) {
      const char* sep = i == 0 ? "" : i + 1 == n ? " or " : ", ";
      paper += sep + ("\"" + std::string(kControllerTypeNames[i].paper) + "\"");
      word += (i == 0 ? "" : ", ") + ("\"" + std::string(kControllerTypeNames[i].word) + "\"");
    }
    return paper + " (or " + word + ")";
  }();
  return text;
}

std::string ControllerParams::validate() const {
  const std::string e = validate_fields(*this);
  if (!e.empty()) return e;
  // The parameters of controller IV and of the baselines count only when selected.
  const auto part = [](const char* name, const std::string& r) { return r.empty() ? r : name + ("." + r); };
  std::string r;
  if (type == ControllerType::Robust) r = part("robust", robust.validate());
  if (type == ControllerType::Pid) r = part("pid", pid.validate());
  if (type == ControllerType::Smc) r = part("smc", smc.validate());
  if (!r.empty()) return r;
  if (!(x1_meas_min < x1_meas_max)) return "x1_meas_min must be below x1_meas_max (both finite)";
  // Every accepted position must give a chamber volume well above zero, or ln V(x1) and
  // A x3 / V(x1) in the laws would be meaningless.
  if (!(model.V(x1_meas_min) >= 0.1 * model.V0))
    return must_be("x1_meas_min", "above -0.9 V0 / A (the chamber volume must stay positive)", x1_meas_min);
  if (!(p_meas_min < p_meas_max)) return "p_meas_min must be in [0, p_meas_max) (both finite)";
  // Tustin keeps the filter stable for any period; a pole beyond Nyquist is still nonsense.
  if (filter_pole * period >= M_PI)
    return must_be("filter_pole", "below pi / period", filter_pole);
  return {};
}

namespace {
// The baselines' gains per valveset, from the sweep of tools/tune_baselines.py on its own random
// step sequences (docs/BASELINES.md), not on the evaluation sequences.
void set_baseline_gains(ControllerParams& p, int valveset) {
  const bool vs1 = valveset == 1;
  if (p.type == ControllerType::Pid) {
    // The sweep chose no integral and no derivative: with the model's p_eq feed-forward the
    // proportional part alone meets the requirement with the fewest openings.
    PidParams& g = p.pid;
    g.kp = vs1 ? 2e7 : 4e7;
    g.ki = 0.0;
    g.kd = 0.0;
    g.frame = 20;  // for valveset II also its 20 ms opening interval
    g.duty_gain = vs1 ? 1.5e-5 : 0.75e-5;
    g.p_dead = 8000.0;
  } else if (p.type == ControllerType::Smc) {
    SmcParams& g = p.smc;
    g.lam = vs1 ? 1000.0 : 500.0;
    g.kpress = vs1 ? 4e-5 : 2e-5;
    g.phi = g.phi_off = 0.4;  // no hysteresis: closing at the layer's edge was best
  }
}
}  // namespace

ControllerParams valveset_controller(int valveset, ControllerType type) {
  ControllerParams p;
  p.model = valveset_model(valveset);
  p.type = type;
  if (valveset == 2) {
    p.gains.k = 10.0;
    p.gains.beta1 = 4.0;
    p.gains.lambda1 = 1e-5;
    p.gains.alpha2 = 2.726;
    p.eps = 4.5e-7;
    p.timing.min_open_interval = kValveset2MinOpenInterval;
  }
  if (type == ControllerType::Robust) p.robust.valves = table2_valves(valveset, p.model.R, p.model.T0);
  set_baseline_gains(p, valveset);
  return p;
}

namespace {
ControllerCore make_core(const ControllerParams& p) noexcept {
  switch (p.type) {
    case ControllerType::Robust: return RobustCore(p.model, p.robust, p.period, p.near_zero);
    case ControllerType::Pid: return PidCore(p.model, p.pid, p.period);
    case ControllerType::Smc: return SmcCore(p.model, p.smc);
    default: return PaperLawsCore{};
  }
}

// f(core) on whichever core c holds; std::get_if rather than std::visit, which may throw.
template <class F>
void on_core(ControllerCore& c, F&& f) noexcept {
  if (auto* r = std::get_if<RobustCore>(&c)) f(*r);
  else if (auto* pid = std::get_if<PidCore>(&c)) f(*pid);
  else if (auto* smc = std::get_if<SmcCore>(&c)) f(*smc);
  else if (auto* laws = std::get_if<PaperLawsCore>(&c)) f(*laws);
}
}  // namespace

// The parameters are validated before any core is built from them.
Controller::Controller(const ControllerParams& p) : p_(p) {
  const std::string e = p.validate();
  if (!e.empty()) throw std::invalid_argument(e);
  filter_ = VelocityFilter(p.filter_pole, p.period);
  timing_ = ValveTiming(p.timing, p.period);
  core_ = make_core(p);
  reset();
}

// The laws and the filter start afresh; the valve timing history stays: the valves are where
// they are and opened when they did, so a reset must not buy a valve an early reopening
// (valveset II: once per 20 ms). A new Controller starts with every limit satisfied.
void Controller::reset() noexcept {
  filter_ = VelocityFilter(p_.filter_pole, p_.period);
  on_core(core_, [](auto& c) noexcept { c.reset(); });
  missed_ = 0;
}

void Controller::refuse_law() noexcept {
  on_core(core_, [](auto& c) noexcept { c.refuse(); });
}

LoadEstimate Controller::load_estimate(double x1_ref) const noexcept {
  const RobustCore* r = std::get_if<RobustCore>(&core_);
  return r ? r->load(x1_ref) : LoadEstimate{};
}

void Controller::set_load_estimate(const LoadEstimate& L) noexcept {
  if (RobustCore* r = std::get_if<RobustCore>(&core_)) r->set_load(L);
}

void Controller::mirror(const Controller& live) noexcept {
  filter_ = live.filter_;
  timing_ = live.timing_;
  missed_ = live.missed_;
  core_ = live.core_;  // the same alternative (same parameters): a plain copy of its state
}

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool in_range(double v, double lo, double hi) noexcept {
  return std::isfinite(v) && v >= lo && v <= hi;
}

ControllerOutput refused(OffReason why) noexcept {
  ControllerOutput o;
  o.reason = why;
  o.x2_hat = o.x3 = o.x3_err = o.z1 = o.z2 = o.z3 = o.V1 = o.V2 = o.s = kNaN;
  return o;
}
}  // namespace

ControllerOutput Controller::step(const ControllerInput& in) noexcept {
  const ActuatorModel& m = p_.model;
  // Refusals: never compute a command from a value we do not trust.
  OffReason bad = OffReason::None;
  if (!in_range(in.x1, p_.x1_meas_min, p_.x1_meas_max)) bad = OffReason::BadPosition;
  else if (!in_range(in.p, p_.p_meas_min, p_.p_meas_max)) bad = OffReason::BadPressure;
  else if (in.has_x2 && !in_range(in.x2, -p_.x2_meas_max, p_.x2_meas_max))
    bad = OffReason::BadVelocity;
  if (bad != OffReason::None) {
    ControllerOutput o = refused(bad);
    o.cmd = timing_.force_closed();
    refuse_law();
    if (missed_ < kMaxMissed + 1) ++missed_;
    return o;
  }
  // The filter sees every trusted position, so its estimate stays continuous across a bad
  // reference. After more than kMaxMissed refused samples it restarts at rest: differencing
  // across the gap would read the whole gap's motion as one period's.
  if (missed_ > kMaxMissed) filter_.reset(in.x1);
  missed_ = 0;
  const double x2_filt = filter_.update(in.x1);
  if (!in_range(in.x1_ref, 0.0, m.x1_max)) {
    ControllerOutput o = refused(OffReason::BadReference);
    o.x2_hat = in.has_x2 ? in.x2 : x2_filt;
    o.cmd = timing_.force_closed();
    refuse_law();
    return o;
  }
  const double x2_hat = in.has_x2 ? in.x2 : x2_filt;
  if (auto* r = std::get_if<RobustCore>(&core_)) return step_robust(*r, in, x2_hat);
  if (auto* laws = std::get_if<PaperLawsCore>(&core_)) return step_paper(*laws, in, x2_hat);
  return step_baseline(in, x2_hat);
}

ControllerOutput Controller::step_paper(PaperLawsCore& c, const ControllerInput& in, double x2_hat) noexcept {
  const ActuatorModel& m = p_.model;
  ReferenceTerms& ref = c.ref;
  ControllerOutput o;
  const double x1 = in.x1, x1s = in.x1_ref;
  o.x2_hat = x2_hat;
  // The reference's terms (3 exps) only when x1* changed, bit for bit (so the outputs are those
  // of the laws computed afresh); one exp and one log per tick at the position.
  if (std::memcmp(&x1s, &ref.x1s, sizeof x1s) != 0) ref = reference_terms(m, x1s);
  const PositionTerms at = position_terms(m, x1);
  const double log_v = log_volume_ratio(at, ref);
  o.x3 = in.p * at.V;  // eq (21)
  o.x3_err = o.x3 - ref.x3_star;
  const BacksteppingZ z = backstepping_z(m, p_.gains, at, o.x2_hat, o.x3, x1s);
  o.z1 = z.z1;
  o.z2 = z.z2;
  o.z3 = z.z3;
  o.V1 = V1(p_.gains, z);
  o.s = s_of(m, p_.gains, o.x3, log_v, ref);
  o.V2 = V2(m, p_.gains, at, o.x2_hat, o.x3, log_v, ref);

  // The dual-mode switch, eq (20): the local law w1 inside Omega1 (here V1 <= eps, the invariant
  // level of eqs (12)-(13)), the global law w2 elsewhere.
  const bool local = p_.type == ControllerType::Local ||
                     (p_.type == ControllerType::Combined && o.V1 <= p_.eps);
  o.law = local ? Law::Local : Law::Global;
  o.w_law = local ? w1_sign(z) : w2_sign(o.s);

  // The practical rules of Section IV (docs/EQUATIONS.md): "the controller is shut down and
  // w = 0 whenever |x~1| < 0.4 mm" (the dead band, against chattering), and "when x1 is close
  // to 0" (near_zero; here only an exhaust is shut down, see ControllerParams::near_zero).
  int w = o.w_law;
  if (std::fabs(z.z1) < p_.dead_band) {
    o.law = Law::Off;
    o.reason = OffReason::DeadBand;
    w = 0;
  } else if (x1 < p_.near_zero && w < 0) {
    o.law = Law::Off;
    o.reason = OffReason::NearZero;
    w = 0;
  }
  const ValveCommand want = command_from_w(w);
  o.cmd = timing_.apply(want);
  o.timing_limited = !(o.cmd == want);
  return o;
}

ControllerOutput Controller::step_robust(RobustCore& robust, const ControllerInput& in, double x2_hat) noexcept {
  const ActuatorModel& m = p_.model;
  ControllerOutput o;
  o.x2_hat = x2_hat;
  o.x3 = in.p * m.V(in.x1);  // eq (21)
  o.x3_err = o.x3 - robust.x3_target(in.x1_ref, in.x1_ref > in.x1 ? 1 : -1);
  o.z1 = in.x1 - in.x1_ref;
  o.z2 = o.z3 = o.V1 = o.V2 = o.s = kNaN;  // the backstepping and energy coordinates are not used
  o.w_law = robust.want(in.x1, in.p, in.x1_ref);
  o.mode = robust.mode();
  const ValveCommand want = command_from_w(o.w_law);
  o.cmd = timing_.apply(want);
  o.timing_limited = !(o.cmd == want);
  robust.commit(o.cmd.w());
  if (o.w_law != 0)
    o.law = o.mode == RobustMode::Pulse ? Law::Local : Law::Global;
  else
    o.reason = o.mode == RobustMode::Hold ? OffReason::Holding : OffReason::Settling;
  const LoadEstimate L = robust.load(in.x1_ref);
  o.Kl_hat = L.Kl;
  o.Ml_hat = L.Ml;
  o.Ll_hat = L.Ll;
  o.Fc_hat = L.Fc;
  o.p_eq_std = L.p_std;
  o.load_updates = L.updates;
  o.valve_gain_supply = robust.valve_gain(0);
  o.valve_gain_exhaust = robust.valve_gain(1);
  return o;
}

ControllerOutput Controller::step_baseline(const ControllerInput& in, double x2_hat) noexcept {
  const ActuatorModel& m = p_.model;
  PidCore* pid = std::get_if<PidCore>(&core_);
  SmcCore* smc = std::get_if<SmcCore>(&core_);
  const BaselineWant b = pid ? pid->want(in.x1, x2_hat, in.p, in.x1_ref)
                             : smc ? smc->want(in.x1, x2_hat, in.p, in.x1_ref) : BaselineWant{};
  ControllerOutput o;
  o.x2_hat = x2_hat;
  o.x3 = in.p * m.V(in.x1);  // eq (21)
  o.x3_err = o.x3 - m.x3_star(in.x1_ref);
  o.z1 = in.x1 - in.x1_ref;
  o.z2 = o.z3 = o.V1 = o.V2 = kNaN;   // the backstepping and energy coordinates are not used
  o.s = pid ? kNaN : b.s;             // the SMC's sliding variable [m/s]
  o.w_law = b.w;
  int w = b.w;
  if (b.hold) {
    o.reason = OffReason::DeadBand;
  } else if (in.x1 < p_.near_zero && w < 0) {
    o.reason = OffReason::NearZero;  // the shared practical rule of I-III
    w = 0;
  } else {
    o.law = Law::Global;  // also the closed part of a PWM frame: the law's own command
  }
  const ValveCommand want = command_from_w(w);
  o.cmd = timing_.apply(want);
  o.timing_limited = !(o.cmd == want);
  return o;
}

}  // namespace clutchctl
