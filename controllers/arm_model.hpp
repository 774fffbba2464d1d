// Rigid-body model of one arm, built from a URDF chain between two named links.
//
// Frames (libfranka's letters): O is the chain's base link (a Panda's panda_link0), every other
// link on the chain is addressed by a FrameId. Poses are X_OF (frame F in O); Jacobians have the
// reference point at the frame's origin.
//
// Construction is off the loop and throws ModelError (naming the file and the link). Every other
// member function is real-time: noexcept and allocation-free (tests/arm_model_alloc_test.cpp
// proves it). Poses and Jacobians come from one forward-kinematics pass over the chain, kept
// until q changes, so several of them at one q cost one pass; Coriolis, gravity and inverse
// dynamics are our own Newton-Euler and gravity passes on the merged chain (KDL's algorithm,
// without its intermediate frames), M is KDL's. Construct models from one thread at a time
// (URDF parsing swaps a process-wide log handler). An ArmModel holds its own workspaces, so it
// is not shared between threads: each controller owns its model (pinocchio's Model/Data habit,
// folded into one object).
#pragma once

#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "controllers/types.hpp"

namespace hil::controllers {

/// A URDF that is missing, malformed, or lacks a named link. what() names the file and link.
class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A link on the model's chain: 0 is the base O, chainLength() - 1 the tip.
struct FrameId {
  int index{0};
  friend bool operator==(FrameId, FrameId) = default;
};

/// Joint limits as the URDF states them.
struct JointLimits {
  Vector7d q_min;    ///< [rad]
  Vector7d q_max;    ///< [rad]
  Vector7d dq_max;   ///< [rad/s]
  Vector7d tau_max;  ///< [Nm]
};

class ArmModel {
 public:
  /// Reads `urdf_path` and builds the chain `base_link` -> `tip_link`, which must hold exactly
  /// kArmDof moving joints. Inertia of links hanging off the chain (a hand's fingers, say) is
  /// folded rigidly into the chain link they hang from, so the dynamics include the mounted load
  /// as FCI's gravity compensation does. Gravity in O is the root link's -9.81 m/s^2 z axis
  /// carried through the fixed joints between the URDF's root and `base_link`.
  /// @throws ModelError naming the file and the link.
  static ArmModel fromFile(const std::string& urdf_path, const std::string& base_link,
                           const std::string& tip_link);
  /// As fromFile, from XML text; `source_name` stands for the file in error messages.
  static ArmModel fromString(std::string_view urdf_xml, std::string_view source_name,
                             const std::string& base_link, const std::string& tip_link);

  ArmModel(ArmModel&&) noexcept;
  ArmModel& operator=(ArmModel&&) noexcept;
  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;
  ~ArmModel();

  // --- description (not real-time where it takes a string) ---------------------------------

  /// @throws ModelError if `link_name` is not on the chain.
  [[nodiscard]] FrameId frame(std::string_view link_name) const;
  [[nodiscard]] FrameId tipFrame() const noexcept;
  [[nodiscard]] int chainLength() const noexcept;  ///< links on the chain, base and tip included
  [[nodiscard]] const std::string& linkName(FrameId frame) const;
  [[nodiscard]] const JointLimits& limits() const noexcept;
  /// Gravitational acceleration expressed in O [m/s^2].
  [[nodiscard]] const Vector3d& gravity_O() const noexcept;
  /// Replaces gravity in O (e.g. a base mounted on a tilted plate the URDF does not describe).
  void setGravity_O(const Vector3d& g_O) noexcept;

  // --- real-time ------------------------------------------------------------------------------
  // Every function below is real-time: noexcept, no allocation, no locks. A FrameId that is not
  // on the chain (from another model, say) cannot throw here: the result is NaN throughout.

  /// X_OF: pose of `frame` in O.
  [[nodiscard]] Isometry3d pose(const Vector7d& q, FrameId frame) noexcept;
  /// O_J_F: maps dq to the twist of F's origin, expressed in O (libfranka zeroJacobian).
  void zeroJacobian(const Vector7d& q, FrameId frame, Jacobian& O_J_F) noexcept;
  /// F_J_F: the same twist expressed in F (libfranka bodyJacobian).
  void bodyJacobian(const Vector7d& q, FrameId frame, Jacobian& F_J_F) noexcept;
  /// M(q) [kg m^2], symmetric positive definite.
  void mass(const Vector7d& q, Matrix7d& M) noexcept;
  /// C(q, dq) dq [Nm] (libfranka coriolis()).
  void coriolis(const Vector7d& q, const Vector7d& dq, Vector7d& c) noexcept;
  /// M(q) ddq + C(q, dq) dq + tau_g(q) [Nm] in one Newton-Euler pass (inverse dynamics with the
  /// model's gravity): what a joint-torque estimator subtracts from the measured torque.
  void inverseDynamics(const Vector7d& q, const Vector7d& dq, const Vector7d& ddq,
                       Vector7d& tau) noexcept;
  /// tau_g(q) [Nm]: the torque that holds the arm still against gravity (libfranka gravity()).
  void gravity(const Vector7d& q, Vector7d& tau_g) noexcept;
  /// One damped-least-squares step toward X_OF_d at `frame`:
  /// dq = J^T (J J^T + lambda^2 I)^-1 e, e = [p_d - p; log(R_d R^T)] in O. Returns dq [rad];
  /// the caller adds it to q (and clamps to limits if it wants to).
  [[nodiscard]] Vector7d ikStep(const Vector7d& q, const Isometry3d& X_OF_d, FrameId frame,
                                double lambda) noexcept;

 private:
  struct Impl;
  explicit ArmModel(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hil::controllers
