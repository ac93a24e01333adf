// IV's estimate of the load: Kl, Ml, Ll and the Coulomb friction Fc from the static balance at
// each rest, and the estimate's error along the current motion from the dynamic balance while
// the piston slides (the path correction, eqs (IV.2), (IV.5)). The rest estimate is either the
// recursive least squares with forgetting of eqs (IV.3)-(IV.4) (rest_stack 0), or (rest_stack
// n) the best fit of a stack of n rests and the prior, re-linearised at every rest, the rests'
// weights fading with their age (eq (IV.10)); both projected onto load_range (docs/
// EQUATIONS.md). From these, the air IV aims at: x3*(x1) of the estimate (eq (IV.1)) and its
// slope.
// Real-time safe: fixed-size state, no allocation, no throw.
#pragma once

#include <Eigen/Core>

#include "controller/robust/params.hpp"
#include "model/actuator.hpp"

namespace clutchctl {

class LoadEstimator {
 public:
  // A friction estimate below this [N] is not taken for friction (noise, a fitted offset).
  static constexpr double kFrictionSure = 20.0;

  LoadEstimator() = default;
  LoadEstimator(const ActuatorModel& m, const RobustParams& p) noexcept;
  // The preset and its prior; no path correction.
  void reset() noexcept;

  // fl of the estimate at x1 [N].
  double fl_hat(double x1) const noexcept;
  // Air at rest at x1 approached in direction d (+1 up, -1 down), with the friction and, in
  // the direction of the current motion, the path correction: x3*(x1) of eq (IV.1) [J].
  double x3_target(double x1, int d) const noexcept;
  // d x3_target / d x1 [J/m], never below 0.3 A P0 (a flat load fixes the position poorly).
  double slope(double x1, int d) const noexcept;
  // The friction estimate [N] and its variance [N^2].
  double friction() const noexcept { return th_(3); }
  double friction_var() const noexcept { return P_(3, 3); }

  // A rest at (x1, p) after a motion in direction d: one RLS step, eqs (IV.3)-(IV.4), or with
  // rest_stack one stack update and fit (IV.10), with the balance's std `noise` [N]. The path
  // correction is left as it is (path_end ends it).
  void rest(double x1, double p, int d, double noise) noexcept;
  // One rest of the stack of eq (IV.10): the balance at a position, from one side.
  struct StackRest {
    double x1 = 0.0, y = 0.0, fc = 0.0;  // position [m], A (p - P0) [N], friction sign
    double w = 0.0;                      // weight [1/N^2]: 1/sigma^2, times `forgetting` per later rest
    int age = 0;                         // later rests since it entered or was last repeated
  };
  // Rests held in the stack (0 for the RLS), and the k-th of them (for tests and diagnostics).
  int stack_size() const noexcept { return n_stack_; }
  const StackRest& stack_rest(int k) const noexcept { return stack_[k]; }
  // A dynamic balance sample while sliding (eq (IV.2)): at x1, pressure p, velocity v and
  // acceleration a (the Savitzky-Golay fit), into the path correction of eq (IV.5).
  void path_sample(double x1, double p, double v, double a) noexcept;
  // No path correction from here on (a rest, a reversal).
  void path_end() noexcept;

  // The estimate, with the std of the equilibrium pressure it gives at x1_ref.
  LoadEstimate load(double x1_ref) const noexcept;
  // Kl, Ml, Ll, Fc clamped into load_range (non-finite ones keep their value), updates as
  // given; the covariance stays.
  void set_load(const LoadEstimate& L) noexcept;

 private:
  using Vec4 = Eigen::Matrix<double, 4, 1>;
  using Mat4 = Eigen::Matrix<double, 4, 4>;
  void path_shape(double x1, double& f0, double& f1) const noexcept;
  void path_reset() noexcept;
  // Sets the estimate to v (Kl, Ml, Ll, Fc) projected into load_range; non-finite entries keep
  // the current value.
  void project(const double (&v)[4]) noexcept;
  // Eq (IV.10): the rest enters the stack, then Gauss-Newton on the stack and the prior.
  void rest_stack(double x1, double y, double fc, double w) noexcept;
  // Gauss-Newton steps of (IV.10) per rest, each from the last (the estimate carries over from
  // rest to rest, so a few suffice).
  static constexpr int kStackIterations = 2;
  static constexpr int kMaxAge = 1 << 30;  // ages saturate here
  void regressor(double x1, double fc, Vec4& phi) const noexcept;

  ActuatorModel m_;
  bool friction_ = true;
  double friction_prior_ = 0.0, friction_init_ = 0.0, forgetting_ = 1.0, dyn_noise_ = 1.0;
  double lo_[4] = {0.0, 0.0, 0.0, 0.0}, hi_[4] = {0.0, 0.0, 0.0, 0.0};  // load_range
  // State.
  Vec4 th_ = Vec4::Zero();  // Kl, Ml, Ll, Fc
  Mat4 P_ = Mat4::Zero();
  int updates_ = 0;
  // The stack of eq (IV.10) (rest_stack > 0), the prior's centre (the preset, or a restored
  // estimate), its information and its std.
  int stack_cap_ = 0;
  StackRest stack_[RobustParams::kMaxStack];
  int n_stack_ = 0;
  Vec4 th0_ = Vec4::Zero();
  Vec4 info0_ = Vec4::Zero(), sd0_ = Vec4::Ones();
  double prior_weight_ = 1.0;
  // The estimate's error along the current motion (direction bias_dir_, 0: none yet):
  // fl + Fc is off by bk_ (1 - exp(-Ll x1)) + bl_ Kl x1 exp(-Ll x1); pc_: its covariance
  // (00, 01, 11).
  double bk_ = 0.0, bl_ = 0.0, pc_[3] = {0.0, 0.0, 0.0};
  int bias_dir_ = 0;
};

}  // namespace clutchctl
