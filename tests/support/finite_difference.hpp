// Central finite differences of forward kinematics: an independent check on analytic Jacobians.
#pragma once

#include "controllers/arm_model.hpp"
#include "controllers/pose_math.hpp"

namespace hil::test {

/// O_J_F by central differences of FK: translation from positions, rotation from the rotation
/// vector of R(q + h e_i) R(q - h e_i)^T / 2h, both expressed in O.
inline controllers::Jacobian numericZeroJacobian(const controllers::ArmModel& model,
                                                 controllers::ArmData& data,
                                                 const controllers::Vector7d& q,
                                                 controllers::FrameId frame, double h = 1e-6) {
  controllers::Jacobian J;
  for (int i = 0; i < controllers::kArmDof; ++i) {
    controllers::Vector7d qp = q, qm = q;
    qp[i] += h;
    qm[i] -= h;
    const Eigen::Isometry3d Xp = model.pose(data, qp, frame), Xm = model.pose(data, qm, frame);
    J.block<3, 1>(0, i) = (Xp.translation() - Xm.translation()) / (2 * h);
    J.block<3, 1>(3, i) =
        controllers::rotationVector(Xp.linear() * Xm.linear().transpose()) / (2 * h);
  }
  return J;
}

}  // namespace hil::test
