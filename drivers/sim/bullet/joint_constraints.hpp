// The arms' joint constraints that add solver rows only while they can act: the hard stops, the
// drives' velocity caps, the brakes. World lists and unlists them in Bullet as well
// (World::Impl::setListed); each step's prepare and flags decide their rows. Private to hil::sim.
#pragma once

#include <cmath>

#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>

namespace hil::sim::bullet {

/// A joint-limit hard stop that adds its solver rows only while the joint is near a stop: far
/// from both stops it cannot act, and 56 idle rows (4 arms) would cost every solver iteration.
class HardStop final : public btMultiBodyJointLimitConstraint {
 public:
  using btMultiBodyJointLimitConstraint::btMultiBodyJointLimitConstraint;
  bool near{true};
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;
};

/// The drive's velocity limit: a motor row whose target is +-dq_max and whose impulse may only
/// slow the joint down (one-sided), present only while |dq| is near dq_max. If it acts, the
/// joint would have passed its limit in this step; the arm device turns that into
/// joint_velocity_violation.
class VelocityCap final : public btMultiBodyJointMotor {
 public:
  VelocityCap(btMultiBody* body, int link, double dq_max, double max_impulse)
      : btMultiBodyJointMotor(body, link, dq_max, max_impulse), dq_max_(dq_max) {}
  bool near{false};
  bool positive{true};  ///< which limit: +dq_max (true) or -dq_max
  void prepare(double dq) {
    near = std::abs(dq) > 0.8 * dq_max_;
    positive = dq >= 0.0;
    setVelocityTarget(positive ? dq_max_ : -dq_max_);
  }
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;

 private:
  double dq_max_;
};

/// A brake: a velocity motor at zero speed whose impulse is bounded by the holding torque; no
/// rows at all while released.
class Brake final : public btMultiBodyJointMotor {
 public:
  using btMultiBodyJointMotor::btMultiBodyJointMotor;
  bool engaged{true};
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;
};

}  // namespace hil::sim::bullet
