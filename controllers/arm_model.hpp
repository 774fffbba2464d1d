// Rigid-body model of one arm, built from a URDF chain between two named links.
//
// Frames (libfranka's letters): O is the chain's base link (a Panda's panda_link0), every other
// link on the chain is addressed by a FrameId. Poses are X_OF (frame F in O); Jacobians have the
// reference point at the frame's origin.
//
// Model and data, as pinocchio splits them:
//  - ArmModel is the description (chain, inertias, limits, frames, gravity). It is immutable
//    once built: every query is const, so one model is shared, as a
//    std::shared_ptr<const ArmModel>, by everything that works on the same arm (an arm's
//    controller, the operator side's predictive model of that avatar arm), on any threads.
//    Moving a model keeps its data valid (the description lives behind a pointer).
//  - ArmData is one user's workspace, made by model.makeData(): the per-q caches (joint sines
//    and cosines, every body frame in O) and the KDL solver behind mass(). Each user (a
//    controller, a device, a thread) owns its own; one thread at a time uses it. An ArmData
//    refers to its model and must not outlive it (hold the shared_ptr next to the data,
//    declared before it).
//  - Every real-time call is a const member of the model taking the data first:
//      model.pose(data, q, frame), model.coriolis(data, q, dq, c), ...
//    Several calls at one q with one data cost one forward-kinematics pass (the data keeps it
//    until q changes). Passing data made by another model is a programming error that cannot
//    throw on the loop: the outputs are NaN, as for a FrameId that is not on the chain.
//
// Gravity is part of the description: the URDF root's -9.81 m/s^2 z axis carried into O, or
// ArmModelOptions::gravity_O at construction (a device that knows its mount better than the
// URDF, say). There is no setter: a model that is shared cannot change under its users.
//
// Construction (fromFile, fromString, fromUrdf, makeData) is off the loop: it allocates and
// throws ModelError (naming the file and the link). Parse (fromFile, fromString) from one thread
// at a time, since URDF parsing swaps a process-wide log handler; fromUrdf and makeData() may
// run on any thread. Every real-time member is noexcept and allocation-free
// (tests/arm_model_alloc_test.cpp proves it). Coriolis, gravity and inverse dynamics are our own
// Newton-Euler and gravity passes on the merged chain (KDL's algorithm, without its
// intermediate frames), M is KDL's.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include "controllers/types.hpp"

namespace urdf {
class ModelInterface;  // urdfdom's parsed URDF (controllers/urdf_to_kdl.hpp: parseUrdf)
}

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

/// What a model takes besides the URDF chain.
struct ArmModelOptions {
  /// Gravitational acceleration in O [m/s^2]; empty: the URDF root's -9.81 z axis carried
  /// through the fixed joints between the root and the base link.
  std::optional<Vector3d> gravity_O;
};

namespace detail {
struct ArmModelImpl;
struct ArmDataImpl;
}  // namespace detail

/// One user's workspace for an ArmModel (see the file comment). Move-only; make another with
/// model.makeData().
class ArmData {
 public:
  ArmData(ArmData&&) noexcept;
  ArmData& operator=(ArmData&&) noexcept;
  ArmData(const ArmData&) = delete;
  ArmData& operator=(const ArmData&) = delete;
  ~ArmData();

 private:
  friend class ArmModel;
  explicit ArmData(std::unique_ptr<detail::ArmDataImpl> impl);
  std::unique_ptr<detail::ArmDataImpl> impl_;
};

class ArmModel {
 public:
  /// Reads `urdf_path` and builds the chain `base_link` -> `tip_link`, which must hold exactly
  /// kArmDof moving joints. Inertia of links hanging off the chain (a hand's fingers, say) is
  /// folded rigidly into the chain link they hang from, so the dynamics include the mounted load
  /// as FCI's gravity compensation does.
  /// @throws ModelError naming the file and the link.
  static ArmModel fromFile(const std::string& urdf_path, const std::string& base_link,
                           const std::string& tip_link, const ArmModelOptions& options = {});
  /// As fromFile, from XML text; `source_name` stands for the file in error messages.
  static ArmModel fromString(std::string_view urdf_xml, std::string_view source_name,
                             const std::string& base_link, const std::string& tip_link,
                             const ArmModelOptions& options = {});
  /// As fromFile, from a URDF parsed already: parsing is most of what building a model costs,
  /// so whoever builds several models of one file (an assembly's arms, a device's model and its
  /// controllers') parses it once and builds them all from it. There is no hidden cache.
  static ArmModel fromUrdf(const urdf::ModelInterface& urdf, std::string_view source_name,
                           const std::string& base_link, const std::string& tip_link,
                           const ArmModelOptions& options = {});

  ArmModel(ArmModel&&) noexcept;
  ArmModel& operator=(ArmModel&&) noexcept;
  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;
  ~ArmModel();

  /// A fresh workspace for this model. Not real-time (allocates).
  [[nodiscard]] ArmData makeData() const;

  // --- description (not real-time where it takes or returns a string) ----------------------

  /// @throws ModelError if `link_name` is not on the chain.
  [[nodiscard]] FrameId frame(std::string_view link_name) const;
  [[nodiscard]] FrameId tipFrame() const noexcept;
  [[nodiscard]] int chainLength() const noexcept;  ///< links on the chain, base and tip included
  [[nodiscard]] const std::string& linkName(FrameId frame) const;
  [[nodiscard]] const JointLimits& limits() const noexcept;
  /// Gravitational acceleration expressed in O [m/s^2].
  [[nodiscard]] const Vector3d& gravity_O() const noexcept;

  // --- real-time ------------------------------------------------------------------------------
  // Every function below is real-time: noexcept, no allocation, no locks; it writes only to
  // `data` and its outputs. A FrameId that is not on the chain (from another model, say), or a
  // data made by another model, cannot throw here: the result is NaN throughout.

  /// X_OF: pose of `frame` in O.
  [[nodiscard]] Isometry3d pose(ArmData& data, const Vector7d& q, FrameId frame) const noexcept;
  /// O_J_F: maps dq to the twist of F's origin, expressed in O (libfranka zeroJacobian).
  void zeroJacobian(ArmData& data, const Vector7d& q, FrameId frame,
                    Jacobian& O_J_F) const noexcept;
  /// F_J_F: the same twist expressed in F (libfranka bodyJacobian).
  void bodyJacobian(ArmData& data, const Vector7d& q, FrameId frame,
                    Jacobian& F_J_F) const noexcept;
  /// M(q) [kg m^2], symmetric positive definite.
  void mass(ArmData& data, const Vector7d& q, Matrix7d& M) const noexcept;
  /// C(q, dq) dq [Nm] (libfranka coriolis()).
  void coriolis(ArmData& data, const Vector7d& q, const Vector7d& dq, Vector7d& c) const noexcept;
  /// M(q) ddq + C(q, dq) dq + tau_g(q) [Nm] in one Newton-Euler pass (inverse dynamics with the
  /// model's gravity): what a joint-torque estimator subtracts from the measured torque.
  void inverseDynamics(ArmData& data, const Vector7d& q, const Vector7d& dq, const Vector7d& ddq,
                       Vector7d& tau) const noexcept;
  /// tau_g(q) [Nm]: the torque that holds the arm still against gravity (libfranka gravity()).
  void gravity(ArmData& data, const Vector7d& q, Vector7d& tau_g) const noexcept;
  /// One damped-least-squares step toward X_OF_d at `frame`:
  /// dq = J^T (J J^T + lambda^2 I)^-1 e, e = [p_d - p; log(R_d R^T)] in O. Returns dq [rad];
  /// the caller adds it to q (and clamps to limits if it wants to).
  [[nodiscard]] Vector7d ikStep(ArmData& data, const Vector7d& q, const Isometry3d& X_OF_d,
                                FrameId frame, double lambda) const noexcept;

 private:
  explicit ArmModel(std::unique_ptr<detail::ArmModelImpl> impl);
  std::unique_ptr<detail::ArmModelImpl> impl_;
};

}  // namespace hil::controllers
