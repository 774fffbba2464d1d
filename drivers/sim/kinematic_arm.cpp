#include "drivers/sim/kinematic_arm.hpp"

namespace hil::sim {

KinematicArm::KinematicArm(World& world, ArmId arm) : world_(world), arm_(arm) {
  world_.armJointState(arm_, q_, dq_);
  dq_.setZero();
  // Nothing holds it between two follow()s but this hook: no brakes, no motors.
  world_.setArmBrakes(arm_, controllers::Vector7d::Zero());
  world_.addStepHook(*this);
}

KinematicArm::~KinematicArm() { world_.removeStepHook(*this); }

void KinematicArm::follow(const controllers::Vector7d& q,
                          const controllers::Vector7d& dq) noexcept {
  q_ = q;
  dq_ = dq;
}

void KinematicArm::beforeStep(TimeNs /*t_end*/) noexcept {
  try {
    // Gravity pulls the links during the step (g dt^2 / 2: 5 um in 1 ms); the next step puts
    // them back where the real arm is, so the error never adds up.
    world_.setArmState(arm_, q_, dq_);
  } catch (...) {
    // setArmState throws only for an invalid arm id, which the constructor already checked.
  }
}

}  // namespace hil::sim
