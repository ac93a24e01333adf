// IV's landing aim (controller/robust/landing_aim.hpp): long moves on a sticking piston learn
// to aim short of the overshoot friction freezes.
#include "check.hpp"
#include "controller/robust/landing_aim.hpp"

using namespace clutchctl;

TEST_CASE("a long move that froze past its target teaches its direction's aim, by land_rate, within land_max") {
  RobustParams rp;  // land_rate 0.3, land_min 1 mm, land_max 0.5 mm
  LandingAim a(rp);
  a.new_target(6e-3, 2e-3);  // 4 mm: a long move up
  CHECK(a.aim(+1, true) == 0.0);
  a.move_ended(+1);
  a.rest(6.2e-3, 6e-3, true);  // froze 0.2 mm past
  CHECK(a.learnt(+1) == 0.0 + 0.3 * 1.0 * (6.2e-3 - 6e-3));
  CHECK(a.learnt(-1) == 0.0);
  CHECK(a.aim(+1, true) == a.learnt(+1));
  a.rest(6.2e-3, 6e-3, true);  // a second rest without a move teaches nothing
  CHECK(a.learnt(+1) == 0.3 * (6.2e-3 - 6e-3));
  for (int k = 0; k < 50; ++k) {
    a.new_target(1e-3, 6e-3);
    a.move_ended(-1);
    a.rest(0.0, 1e-3, true);  // 1 mm past downwards, every time
  }
  CHECK(a.learnt(-1) == rp.land_max);
}

TEST_CASE("no aim: short moves, a piston not seen to stick, no friction, land_rate 0") {
  RobustParams rp;
  LandingAim a(rp);
  a.new_target(6.5e-3, 6e-3);  // 0.5 mm: short
  a.move_ended(+1);
  a.rest(6.7e-3, 6.5e-3, true);
  CHECK(a.learnt(+1) == 0.0);
  a.new_target(9e-3, 6e-3);
  a.move_ended(+1);
  a.rest(9.2e-3, 9e-3, false);  // not stuck
  CHECK(a.learnt(+1) == 0.0 && a.aim(+1, false) == 0.0);
  RobustParams no_friction = rp, no_rate = rp;
  no_friction.friction = false;
  no_rate.land_rate = 0.0;
  for (const RobustParams& off : {no_friction, no_rate}) {
    LandingAim b(off);
    b.new_target(9e-3, 6e-3);
    b.move_ended(+1);
    b.rest(9.2e-3, 9e-3, true);
    CHECK(b.learnt(+1) == 0.0 && !b.on(true));
  }
  a.reset();
  CHECK(a.learnt(+1) == 0.0 && a.learnt(-1) == 0.0);
}

TEST_MAIN()
