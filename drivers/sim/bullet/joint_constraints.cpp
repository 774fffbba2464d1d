#include "drivers/sim/bullet/joint_constraints.hpp"

namespace hil::sim::bullet {

void HardStop::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                    const btContactSolverInfo& info) {
  if (near) btMultiBodyJointLimitConstraint::createConstraintRows(rows, data, info);
}

void VelocityCap::createConstraintRows(btMultiBodyConstraintArray& rows,
                                       btMultiBodyJacobianData& data,
                                       const btContactSolverInfo& info) {
  if (!near) return;
  const int first = rows.size();
  btMultiBodyJointMotor::createConstraintRows(rows, data, info);
  for (int r = first; r < rows.size(); ++r) {
    // Only an impulse against the motion: below the limit the cap must do nothing.
    if (positive) {
      rows[r].m_upperLimit = 0.0;
    } else {
      rows[r].m_lowerLimit = 0.0;
    }
  }
}

void Brake::createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                                 const btContactSolverInfo& info) {
  if (engaged) btMultiBodyJointMotor::createConstraintRows(rows, data, info);
}

}  // namespace hil::sim::bullet
