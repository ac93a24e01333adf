// A piston that sticks freezes a move's overshoot: it stops where its swing turns, not at the
// balance. Per direction (up, down), how far short of the target long moves aim, learnt by
// integral action from the first rest after each long move; only once the piston was seen to
// stick (pulse_lessons.hpp) and with friction in the model. Real-time safe, pure state.
#pragma once

#include <algorithm>
#include <cmath>

#include "controller/robust/params.hpp"

namespace clutchctl {

class LandingAim {
 public:
  LandingAim() = default;
  explicit LandingAim(const RobustParams& p) noexcept
      : on_(p.friction && p.land_rate > 0.0), rate_(p.land_rate), min_(p.land_min), max_(p.land_max) {}
  void reset() noexcept {
    land_[0] = land_[1] = 0.0;
    long_move_ = false;
    dir_ = 0;
  }

  // Learnt and used only on a piston seen to stick.
  bool on(bool stuck) const noexcept { return on_ && stuck; }
  // A new target x1_ref, set with the piston at x1: a long move if it is more than land_min
  // away (counted from where the target was set).
  void new_target(double x1_ref, double x1) noexcept {
    dir_ = 0;
    long_move_ = std::fabs(x1_ref - x1) > min_;
  }
  // How far short of the target a move in direction d aims [m].
  double aim(int d, bool stuck) const noexcept { return on(stuck) && long_move_ ? land_[side(d)] : 0.0; }
  // The move in direction d ended: its first rest teaches the aim (long moves only).
  void move_ended(int d) noexcept { dir_ = long_move_ ? d : 0; }
  // A rest at xa with the target x1_ref: after a long move, how far past its target it froze.
  void rest(double xa, double x1_ref, bool stuck) noexcept {
    if (dir_ != 0 && on(stuck)) {
      double& l = land_[side(dir_)];
      l = std::clamp(l + rate_ * double(dir_) * (xa - x1_ref), -max_, max_);
    }
    dir_ = 0;
  }
  double learnt(int d) const noexcept { return land_[side(d)]; }

 private:
  static int side(int d) noexcept { return d > 0 ? 0 : 1; }  // up 0, down 1

  bool on_ = false;
  double rate_ = 0.0, min_ = 0.0, max_ = 0.0;
  double land_[2] = {0.0, 0.0};  // per direction: how far short of the target moves aim [m]
  bool long_move_ = false;       // the current target is more than land_min from where it was set
  int dir_ = 0;                  // direction of the move whose first rest is pending (0: none)
};

}  // namespace clutchctl
