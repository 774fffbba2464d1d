// KinematicArm: a real arm's body in the simulated world. The world has the arm (its URDF, its
// mount) but nothing simulates it: before every physics step its joints are set to the real
// arm's newest measured q and dq, so its links are where the real ones are, and during the step
// they move with the measured velocity. Simulated objects, the hands' contact sensing, cameras
// and criteria see it; it pushes what it meets (contacts resolve against its links), while
// nothing in the world can push it back: the next step puts it where the real arm is again. The
// real arm's own sensors (its joint torques, a real wrist sensor) feel only the real world.
//
// Used for a self-clocked real arm (fci://) in a real-time run without --emulate: the world loop
// feeds it what the arm's loop last measured (hil/engine/realtime.cpp).
#pragma once

#include "controllers/types.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {

class KinematicArm final : private StepHook {
 public:
  /// Registers with `world` (which must outlive it); the arm holds its current joints until
  /// follow() is first called.
  KinematicArm(World& world, ArmId arm);
  ~KinematicArm() override;
  KinematicArm(const KinematicArm&) = delete;
  KinematicArm& operator=(const KinematicArm&) = delete;

  /// The real arm's measured joints [rad, rad/s], for the next step. Real-time.
  void follow(const controllers::Vector7d& q, const controllers::Vector7d& dq) noexcept;

 private:
  void beforeStep(TimeNs t_end) noexcept override;
  void afterStep(TimeNs) noexcept override {}

  World& world_;
  ArmId arm_;
  controllers::Vector7d q_, dq_;
};

}  // namespace hil::sim
