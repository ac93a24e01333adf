// The simulated actuator: model (1) integrated by fixed-step RK4, advanced one controller period
// at a time from the valve command, with dead stops, valve options and sampled measurements.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "model/actuator.hpp"
#include "model/fields.hpp"
#include "model/valve_command.hpp"
#include "plant/change_schedule.hpp"
#include "plant/friction.hpp"
#include "plant/rng.hpp"
#include "plant/supply_tank.hpp"

namespace clutchctl {

using State = Eigen::Matrix<double, 3, 1>;  // x1 [m], x2 [m/s], x3 = p V [J]

// Model (1) on scalars, with the products of parameters taken once: the plant's inner loop.
// The same operations in the same order as ActuatorModel's V and fl (the products A P0 and R T0
// were there evaluated the same way every time), so every result is bit-identical to them.
struct ModelRhs {
  explicit ModelRhs(const ActuatorModel& m) noexcept
      : A(m.A), V0(m.V0), Kl(m.Kl), neg_Ll(-m.Ll), Ml(m.Ml), D(m.D), M(m.M), AP0(m.A * m.P0),
        RT0(m.R * m.T0) {}
  double V(double x1) const noexcept { return V0 + A * x1; }
  double fl(double x1) const noexcept { return Kl * (1.0 - std::exp(neg_Ll * x1)) - Ml * x1; }
  // Net force on the piston other than friction [N]: load, damping, pressure, ambient; V = V(x1).
  double force(double x1, double x2, double x3, double V) const noexcept {
    return -fl(x1) - D * x2 + A * x3 / V - AP0;
  }
  double A, V0, Kl, neg_Ll, Ml, D, M, AP0, RT0;
};

// Model (1): x' for state x and net mass flow mdot [kg/s] into the chamber (the paper's w;
// in the code `w` is only the valve command +1 / 0 / -1). Pure; no dead stops
// (they are impacts, handled by the integrator).
inline State derivative(const ActuatorModel& m, const State& x, double mdot) noexcept {
  const ModelRhs r(m);
  State d;
  d(0) = x(1);
  d(1) = r.force(x(0), x(1), x(2), r.V(x(0))) / r.M;
  d(2) = r.RT0 * mdot;
  return d;
}

enum class FlowModel : std::uint8_t {
  Ideal = 0,    // flow follows the command: +-Umax (the paper's model); no flow past PS or P0
  Orifice = 1,  // compressible orifice flow from the pressure ratio (choked / subsonic)
};

// Described (units, limits) by for_each_field.
struct PlantParams {
  ActuatorModel model;
  double umax_supply = rated_umax(model);
  double umax_exhaust = rated_umax(model);  // realistic: Table II's kExhaustValveFlowLps
  FlowModel flow = FlowModel::Ideal;
  double kappa = 1.4;
  // Valve switching delays (Table II) and a pure dead time before them (Table IV).
  double supply_open_delay = 0.0, supply_close_delay = 0.0;
  double exhaust_open_delay = 0.0, exhaust_close_delay = 0.0;
  double dead_time = 0.0;
  int substeps = 4;  // halving the step changes no metric (tested)
  double period = 1e-3;
  // Measurement noise (standard deviation) and quantisation step; 0 = off.
  double x1_noise = 0.0, x1_quant = 0.0;
  double p_noise = 0.0, p_quant = 0.0;
  std::uint64_t seed = 1;
  // Initial state: at rest at x1_init with chamber pressure p_init (NaN: ambient P0).
  double x1_init = 0.0, x2_init = 0.0, p_init = std::nan("");
  // Truck plant options (plant/friction.hpp, plant/supply_tank.hpp); both off by default, and
  // off they leave the integration exactly as above.
  FrictionParams friction;
  SupplyTankParams supply_tank;

  template <class F> static void for_each_field(F&& fn) {
    using namespace field;
    using S = PlantParams;
    fn(plain("model", "the simulated actuator"), &S::model);
    // A valve of 1 g/s (0.8 l/s) to 1 kg/s (60 times Table II's), delays up to 0.1 s (Table II's
    // are milliseconds), noise and quantisation up to the 0.1 m stroke and 100 bar.
    constexpr double kFlow = 1.0, kDelay = 0.1;
    fn(range("umax_supply", "kg/s", 1e-6, kFlow, "supply valve's rated flow (orifice: the choked flow from PS)"),
       &S::umax_supply);
    fn(range("umax_exhaust", "kg/s", 1e-6, kFlow, "exhaust valve's rated flow (orifice: the choked flow from PS)"),
       &S::umax_exhaust);
    fn(range("flow", "", 0.0, 1.0, "valve flow model: ideal (+-Umax) or orifice", 0, "ideal or orifice"),
       &S::flow);
    fn(range("kappa", "", 1.0, 2.0, "ratio of specific heats (orifice flow)",
             FieldInfo::kMinOpen | FieldInfo::kMaxOpen),
       &S::kappa);
    fn(range("supply_open_delay", "s", 0.0, kDelay, "supply valve opening time"), &S::supply_open_delay);
    fn(range("supply_close_delay", "s", 0.0, kDelay, "supply valve closing time"), &S::supply_close_delay);
    fn(range("exhaust_open_delay", "s", 0.0, kDelay, "exhaust valve opening time"), &S::exhaust_open_delay);
    fn(range("exhaust_close_delay", "s", 0.0, kDelay, "exhaust valve closing time"), &S::exhaust_close_delay);
    fn(range("dead_time", "s", 0.0, kDelay, "pure dead time before the valve delays"), &S::dead_time);
    fn(range("substeps", "", 1.0, 10000.0, "RK4 steps per period"), &S::substeps);
    fn(range("period", "s", 1e-6, 1.0, "controller period"), &S::period);
    fn(range("x1_noise", "m", 0.0, 0.1, "position noise, standard deviation"), &S::x1_noise);
    fn(range("x1_quant", "m", 0.0, 0.1, "position quantisation step"), &S::x1_quant);
    fn(range("p_noise", "Pa", 0.0, 1e7, "pressure noise, standard deviation"), &S::p_noise);
    fn(range("p_quant", "Pa", 0.0, 1e7, "pressure quantisation step"), &S::p_quant);
    // Every uint64 is a seed: the rule only says so (Python refuses -1 with it).
    fn(range("seed", "", -kNoLimit, kNoLimit, "noise generator seed", 0, "a whole number in [0, 2^64 - 1]"),
       &S::seed);
    fn(range("x1_init", "m", 0.0, kNoLimit, "initial position, at rest", 0, "in [0, model.x1_max]"),
       &S::x1_init);
    fn(range("x2_init", "m/s", -100.0, 100.0, "initial velocity"), &S::x2_init);
    fn(range("p_init", "Pa", 0.0, 1e7, "initial absolute chamber pressure (NaN: ambient P0)",
             FieldInfo::kMinOpen | FieldInfo::kNanOk, "in (0, 1e+07] Pa (or NaN for ambient)"),
       &S::p_init);
    // Checked by validate() in its own code: the tank's limits depend on model.P0.
    fn(plain("friction", "piston friction of the truck plant (off by default)", FieldInfo::kCheckedByParent),
       &S::friction);
    fn(plain("supply_tank", "supply tank of the truck plant (off by default)", FieldInfo::kCheckedByParent),
       &S::supply_tank);
  }

  std::string validate() const;
};

// Appendix A presets; `realistic` adds Table II delays, the Table IV dead time, orifice flow
// and the 16 l/s exhaust. Throws std::invalid_argument for a valveset other than 1 or 2.
PlantParams valveset_plant(int valveset, bool realistic = false);

struct Measurement {
  double x1;  // [m]
  double p;   // absolute [Pa]
};

// Pending valve transitions per valve: at most one per period, so validate() bounds the dead
// time plus the longest delay to kEventQueue - 4 periods and the queue can never overflow.
constexpr int kEventQueue = 32;

class Plant {
 public:
  // Throws std::invalid_argument with the validate() message (configure time).
  explicit Plant(const PlantParams& p);

  // Back to the initial state of the parameters, time 0, generator reseeded.
  void reset() noexcept;
  // At rest-or-moving state x (x3 = p V) now; valves closed, no pending events (a tank keeps
  // its pressure; with friction, a piston at rest sticks or breaks away per the force test).
  void set_state(const State& x) noexcept;

  // Samples position and pressure now (draws noise). Real-time safe.
  Measurement measure() noexcept;
  // Advances one period with the command held (zero-order hold). Real-time safe.
  void step(ValveCommand cmd) noexcept;

  const State& state() const noexcept { return x_; }
  double pressure() const noexcept { return x_(2) / p_.model.V(x_(0)); }
  double time() const noexcept { return double(k_) * p_.period; }
  std::int64_t period_index() const noexcept { return k_; }
  double air_in() const noexcept { return m_in_; }    // supplied so far [kg]
  double air_out() const noexcept { return m_out_; }  // exhausted so far [kg]
  bool supply_open() const noexcept { return valve_[0].open; }   // physical valve state
  bool exhaust_open() const noexcept { return valve_[1].open; }
  // Mass flows [kg/s] into and out of the chamber at state x with the given valve states.
  void flows(const State& x, bool supply, bool exhaust, double& in, double& out) const noexcept;
  const PlantParams& params() const noexcept { return p_; }
  // Truck options: supply pressure [Pa abs] (the tank's, else model.PS), whether friction holds
  // the piston at rest, whether the compressor is loaded, air it delivered so far [kg].
  double supply_pressure() const noexcept { return supply_from(pt_); }
  // A supply failure (the bench twin's fault injection): the supply line at ps [Pa abs] from
  // now on, whatever the tank holds (P0: vented to atmosphere; a check valve keeps the chamber
  // from venting back through it); NaN restores the normal supply. Real-time safe.
  void set_supply_override(double ps) noexcept { ps_override_ = ps; }
  // A clutch that changes while it runs (plant/change_schedule.hpp): applied now, and every
  // period from now on starts by applying the schedule's change at its start time (so what is
  // read between two periods, e.g. supply_pressure(), is still the last period's) (the load, the
  // valves' capacities and closing delays, a supply ceiling; the parameters above stay the
  // plant's own). reset() starts the schedule again from t = 0; an empty schedule is none.
  // Throws std::invalid_argument (configure time: validate() of the schedule, or closing delays
  // that would exceed the valve event queue).
  void set_changes(const ChangeSchedule& s);
  const ChangeSchedule& changes() const noexcept { return changes_; }
  // The change in force now (identity without a schedule).
  const PlantChange& change() const noexcept { return change_; }
  bool stuck() const noexcept { return stuck_; }
  bool compressor_on() const noexcept { return loaded_; }
  double air_compressor() const noexcept { return m_comp_; }

 private:
  struct Event {
    double t;
    bool open;
  };
  struct Valve {
    bool open = false;       // physical
    bool commanded = false;  // last command seen
    std::array<Event, kEventQueue> q{};  // pending transitions, in time order
    int head = 0, n = 0;
  };
  void schedule(Valve& v, bool open, double t) noexcept;
  static void apply_due(Valve& v, double t) noexcept;
  void rk4(double h) noexcept;
  // rk4 for one valve state (supply S, exhaust E open; orifice flow O) on scalars, for n
  // substeps of the period from substep j (no valve event inside them) or for one step h.
  template <bool S, bool E, bool O> void rk4_substeps(int j, int n) noexcept;
  template <bool S, bool E, bool O> void rk4_one(double h) noexcept;
  template <bool S, bool E, bool O>
  void rk4_scalar(double h, double& x1, double& x2, double& x3, double& m_in, double& m_out) const noexcept;
  // Chamber flows [kg/s] at pressure p from supply pressure ps, for one valve state.
  template <bool S, bool E, bool O> void flows_at(double p, double ps, double& in, double& out) const noexcept;
  // Chamber flows from supply pressure ps [Pa].
  void flows_from(const State& x, double ps, bool supply, bool exhaust, double& in, double& out) const noexcept;
  double psi(double r) const noexcept;
  // The supply pressure with tank pressure pt: the override, the tank's, or model.PS.
  double supply_from(double pt) const noexcept {
    const double ps = !std::isnan(ps_override_) ? ps_override_ : p_.supply_tank.enabled ? pt : p_.model.PS;
    return std::fmin(ps, change_.supply_max);  // the supply ceiling of a change (inf: none)
  }
  // The load, valve gains and closing delays of change c over the plant's own parameters.
  void apply_change(const PlantChange& c) noexcept;
  // The friction / tank integration (plant/truck.cpp): used only when an option is on.
  struct Piece;
  Piece rk4_piece(double h, bool stuck, double dir) const noexcept;
  void accept(const Piece& s) noexcept;
  void settle() noexcept;
  void advance_truck(double h) noexcept;

  PlantParams p_;
  State x_;
  double m_in_ = 0.0, m_out_ = 0.0;
  std::int64_t k_ = 0;
  Valve valve_[2];  // supply, exhaust
  Rng rng_;
  ModelRhs rhs_;
  double k_supply_ = 0.0, k_exhaust_ = 0.0;  // orifice flow gains [kg/(s Pa)]
  double k_supply_ps_ = 0.0;                 // k_supply_ * model.PS [kg/s]
  // The rated flows and closing delays in force (the parameters', or a change's).
  double umax_supply_ = 0.0, umax_exhaust_ = 0.0, supply_close_delay_ = 0.0, exhaust_close_delay_ = 0.0;
  ChangeSchedule changes_;
  PlantChange change_;
  std::size_t change_cursor_ = 0;
  // psi(r): choked below b_crit_ (psi_max_), else sqrt(psi_gain_ max(0, r^psi_a_ - r^psi_b_)).
  double psi_max_ = 0.0, b_crit_ = 0.0, psi_gain_ = 0.0, psi_a_ = 0.0, psi_b_ = 0.0;
  bool truck_ = false;     // friction or tank on
  bool stuck_ = false;     // friction holds the piston (x2 == 0 exactly)
  double dir_ = 0.0;       // sliding direction while not stuck (+1, -1; 0 without friction)
  double pt_ = 0.0;        // tank pressure [Pa]
  bool loaded_ = false;    // compressor loaded
  double m_comp_ = 0.0;    // air delivered by the compressor [kg]
  double ps_override_ = std::nan("");  // set_supply_override
};

}  // namespace clutchctl
