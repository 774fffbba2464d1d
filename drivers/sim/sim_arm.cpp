#include "drivers/sim/sim_arm.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "controllers/urdf_to_kdl.hpp"

namespace hil::sim {

namespace {

using drivers::Status;

/// libfranka's lowpassFilter gain: Ts / (Ts + 1 / (2 pi fc)).
double lowpassGain(double cutoff_hz) noexcept {
  if (cutoff_hz >= 1000.0) return 1.0;  // libfranka's kMaxCutoffFrequency: no filtering
  return kStepS / (kStepS + 1.0 / (2.0 * std::numbers::pi * cutoff_hz));
}

// FCI's torque-rate limit, dtau_max = 1000 Nm/s, checked by backward Euler over 1 ms. The
// tolerance lets libfranka's own limiter output (1000 - eps Nm/s) and rounding through.
constexpr double kMaxTorqueRate = 1000.0;  // [Nm/s]
constexpr double kRateTolerance = 1e-9;    // [Nm]
constexpr int kMaxMissedCommands = 20;     // FCI: 20 lost packets in a row abort the motion

// Published friction model (libfranka.md 5): C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano,
// A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With Retrieval of Feasible
// Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4):4147-4154, 2019:
// tau_f = phi1 / (1 + e^(-phi2 (dq + phi3))) - phi1 / (1 + e^(-phi2 phi3))   [Nm], dq [rad/s].
// The 21 values below are the constants FI_1i, FI_2i, FI_3i of the authors' released model
// (github.com/marcocognetti/FrankaEmikaPandaDynModel, cpp/panda_dyn_model_example/include/
// franka_model.h), checked digit by digit against it; the paper's own table was not available to
// check them against.
constexpr std::array<double, 7> kPhi1{0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489};
constexpr std::array<double, 7> kPhi2{5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336};
constexpr std::array<double, 7> kPhi3{0.039533, 0.025882,  -0.04607, 0.036194,
                                      0.026226, -0.021047, 0.0035526};

}  // namespace

SimArm::SimArm(World& world, std::string name, SimArmConfig config)
    : Arm(std::move(name)), world_(world), config_(std::move(config)) {
  drivers::checkCollisionThresholds(config_.thresholds);
  q_.setZero();
  dq_.setZero();
  q_prev_.setZero();
  g_.setZero();
  dq_prev_.setZero();
  O_J_EE_.setZero();
  O_X_EE_.setIdentity();
}

SimArm::~SimArm() {
  if (hooked_) {
    world_.removeStepHook(*this);
    world_.setArmBrakes(arm_, config_.brake_torque_factor * tau_max_);
  }
}

namespace {

// Gravity in O from the world itself, so a mount the URDF root does not describe (an assembly
// placed rotated in the world file) is still compensated exactly.
Vector3d deviceGravity_O(const World& world, const ArmInfo& info) {
  const Vector3d g_O = info.X_WO.linear().transpose() * world.gravity_W();
  return g_O;
}

}  // namespace

controllers::ArmModel SimArm::deviceModel(const World& world, ArmId arm,
                                          const urdf::ModelInterface& urdf) {
  const ArmInfo& info = world.armInfo(arm);
  // The model's chain ends at the flange F, with everything beyond it (sensor, hand) folded in,
  // and EE is a constant F_T_EE on top, as FCI does it (F_T_EE = F_T_NE NE_T_EE). It also keeps
  // the dynamics independent of how the EE frame is rotated.
  controllers::ArmModelOptions options;
  options.gravity_O = deviceGravity_O(world, info);
  return controllers::ArmModel::fromUrdf(urdf, info.urdf_path, info.base_link, info.flange_link,
                                         options);
}

const std::shared_ptr<const controllers::ArmModel>& SimArm::model() const {
  if (!model_) throw drivers::ConfigurationError(name() + ": not configured");
  return model_;
}

void SimArm::onConfigure() {
  arm_ = world_.arm(config_.base_link);
  const ArmInfo& info = world_.armInfo(arm_);
  const std::string ee = config_.ee_link.empty() ? info.ee_link : config_.ee_link;
  data_.reset();  // before the model it refers to
  if (config_.model) {
    const controllers::ArmModel& m = *config_.model;
    if (m.linkName(controllers::FrameId{0}) != info.base_link ||
        m.linkName(m.tipFrame()) != info.flange_link ||
        m.gravity_O() != deviceGravity_O(world_, info)) {
      throw drivers::ConfigurationError(name() + ": the model handed in is not this arm's " +
                                        "device model (SimArm::deviceModel)");
    }
    model_ = config_.model;
  } else {
    model_ = std::make_shared<const controllers::ArmModel>(
        deviceModel(world_, arm_, *controllers::parseUrdfFile(info.urdf_path)));
  }
  data_.emplace(model_->makeData());
  ee_frame_ = model_->tipFrame();
  flange_body_ = world_.body(info.scope + info.flange_link);
  X_OW_ = info.X_WO.inverse();
  F_X_EE_ = world_.pose(flange_body_).inverse() * world_.pose(world_.body(info.scope + ee));
  q_min_ = info.q_min;
  q_max_ = info.q_max;
  dq_max_ = info.dq_max;
  tau_max_ = info.tau_max;
  damping_ = info.damping;
  world_.armJointState(arm_, q_, dq_);
  q_prev_ = q_;
  dq_prev_ = dq_;
  if (load_) applyLoad();
  updateModel();
  resetEstimator();
  mode_ = user_stop_ ? RobotMode::kUserStopped : RobotMode::kIdle;
  world_.addStepHook(*this);
  hooked_ = true;
  fillState(world_.time());
}

void SimArm::onActivate() {
  // Re-synchronise: the held command becomes "no torque beyond gravity" and the next command
  // starts a fresh motion (its rate is checked against zero, as a new FCI control loop's is).
  tau_d_.setZero();
  tau_d_prev_.setZero();
  received_ = false;
  finish_after_step_ = false;
  missed_in_a_row_ = 0;
  if (mode_ == RobotMode::kMove) mode_ = RobotMode::kIdle;
  fillState(world_.time());
}

void SimArm::onDeactivate() noexcept {
  if (mode_ == RobotMode::kMove) mode_ = RobotMode::kIdle;  // brakes from the next step on
  tau_d_.setZero();
  received_ = false;
}

void SimArm::onShutdown() noexcept {
  if (hooked_) {
    world_.removeStepHook(*this);
    // Powered off: nothing compensates gravity any more, so the brakes hold the arm.
    world_.setArmBrakes(arm_, config_.brake_torque_factor * tau_max_);
  }
  hooked_ = false;
}

Status SimArm::doRead(TimeNs /*now*/, controllers::ArmState& state) {
  state = state_;
  return Status::Ok();
}

Status SimArm::doWrite(TimeNs /*now*/, const controllers::ArmCommand& command) {
  if (user_stop_) return Status::Refused("user stop is engaged");
  switch (mode_) {
    case RobotMode::kReflex:
      return Status::Refused("arm is in a reflex; call requestAutomaticErrorRecovery()");
    case RobotMode::kAutomaticErrorRecovery:
      return Status::Refused("automatic error recovery is still running");
    case RobotMode::kUserStopped: return Status::Refused("user stop is engaged");
    case RobotMode::kIdle:
      // A new motion starts: its errors are the ones that will abort it.
      last_motion_errors_.clear();
      mode_ = RobotMode::kMove;
      tau_d_prev_.setZero();
      missed_in_a_row_ = 0;
      break;
    default: break;
  }
  const Eigen::Map<const Vector7d> tau_d(command.tau_J.data());
  // Backward Euler against the torque the previous cycle applied (FCI differentiates the
  // commands it receives with dt = 1 ms).
  if (((tau_d - tau_d_prev_).cwiseAbs().array() > kMaxTorqueRate * kStepS + kRateTolerance).any()) {
    tau_d_ = tau_d;
    abortMotion(ArmError::controller_torque_discontinuity);
    fillState(world_.time());
    return Status::Fault("motion aborted: controller_torque_discontinuity (above 1000 Nm/s)");
  }
  tau_d_ = tau_d;
  received_ = true;
  finish_after_step_ = command.motion_finished;
  return Status::Ok();
}

Status SimArm::requestAutomaticErrorRecovery() noexcept {
  if (lifecycle() == drivers::Lifecycle::kUnconfigured ||
      lifecycle() == drivers::Lifecycle::kFinalized) {
    return Status::Refused(drivers::kRefusedUnconfigured);
  }
  if (user_stop_) return Status::Refused("release the user stop first");
  if (mode_ == RobotMode::kReflex) {
    mode_ = RobotMode::kAutomaticErrorRecovery;
    rest_time_s_ = 0.0;
    state_.robot_mode = mode_;
  }
  return Status::Ok();  // nothing to recover is not an error (as on the real arm)
}

void SimArm::setCollisionBehavior(const controllers::CollisionThresholds& thresholds) {
  drivers::checkCollisionThresholds(thresholds);
  config_.thresholds = thresholds;
}

void SimArm::setLoad(const drivers::ArmLoad& load) {
  drivers::checkArmLoad(load);
  load_ = load;
  if (!model_) return;  // applied at configure()
  applyLoad();
  updateModel();
  fillState(world_.time());
}

void SimArm::applyLoad() {
  if (!urdf_load_known_) {
    // What the URDF mounts beyond the flange, in F: the load the device model folds in. The
    // URDF file is the world's for this arm (parsed here, once: setLoad is a configure call).
    const ArmInfo& info = world_.armInfo(arm_);
    const urdf::ModelInterfaceSharedPtr urdf = controllers::parseUrdfFile(info.urdf_path);
    const urdf::LinkConstSharedPtr flange = urdf->getLink(info.flange_link);
    KDL::RigidBodyInertia beyond = KDL::RigidBodyInertia::Zero();
    for (const urdf::JointSharedPtr& j : flange->child_joints) {
      beyond = beyond + controllers::toKdlFrame(j->parent_to_joint_origin_transform) *
                            controllers::subtreeInertia(*urdf->getLink(j->child_link_name));
    }
    urdf_load_mass_ = beyond.getMass();
    F_c_urdf_load_ = Vector3d(beyond.getCOG().x(), beyond.getCOG().y(), beyond.getCOG().z());
    urdf_load_known_ = true;
  }
  load_mass_ = load_->mass;
  F_c_load_ = Vector3d(load_->F_x_Cload[0], load_->F_x_Cload[1], load_->F_x_Cload[2]);
  load_differs_ = true;
  g_load_.setZero();
}

void SimArm::setUserStop(bool pressed) noexcept {
  user_stop_ = pressed;
  if (pressed) {
    if (mode_ == RobotMode::kMove) tau_d_.setZero();
    mode_ = RobotMode::kUserStopped;
  } else if (mode_ == RobotMode::kUserStopped) {
    mode_ = current_errors_.any() ? RobotMode::kReflex : RobotMode::kIdle;
  }
  received_ = false;
  state_.robot_mode = mode_;
}

void SimArm::raiseReflex(ArmError error) noexcept {
  if (mode_ != RobotMode::kMove) return;
  abortMotion(error);
  fillState(world_.time());
}

void SimArm::abortMotion(ArmError error) noexcept {
  current_errors_.set(error);
  last_motion_errors_.set(error);
  mode_ = RobotMode::kReflex;
  received_ = false;
  finish_after_step_ = false;
}

Vector7d SimArm::frictionTorque(const Vector7d& dq) const noexcept {
  Vector7d tau_f;
  for (int i = 0; i < kArmJoints; ++i) {
    const auto j = static_cast<std::size_t>(i);
    tau_f[i] = kPhi1[j] / (1.0 + std::exp(-kPhi2[j] * (dq[i] + kPhi3[j]))) -
               kPhi1[j] / (1.0 + std::exp(-kPhi2[j] * kPhi3[j]));
  }
  return tau_f;
}

void SimArm::resetEstimator() noexcept {
  ddq_filtered_.setZero();
  tau_ext_filtered_.setZero();
  O_F_ext_.setZero();
  K_F_ext_.setZero();
}

void SimArm::updateModel() noexcept {
  const controllers::ArmModel& m = *model_;
  controllers::ArmData& d = *data_;
  // The flange pose from the simulator's own forward kinematics (the same URDF chain, equal to
  // the model's to 1e-9: tests/sim_world_test.cpp), which it has computed anyway.
  const Isometry3d O_X_F = X_OW_ * world_.pose(flange_body_);
  O_X_EE_ = O_X_F * F_X_EE_;
  controllers::Jacobian O_J_F;
  m.zeroJacobian(d, q_, ee_frame_, O_J_F);
  // Move the Jacobian's reference point from F to EE: v_EE = v_F + w x (p_EE - p_F).
  const Vector3d r = O_X_EE_.translation() - O_X_F.translation();
  O_J_EE_ = O_J_F;
  for (int i = 0; i < kArmJoints; ++i) {
    O_J_EE_.col(i).head<3>() += O_J_F.col(i).tail<3>().cross(r);
  }
  m.gravity(d, q_, g_);
  if (load_differs_) {
    // A point mass m at c (in F) needs tau = J_c^T (-m g_O), with the linear rows of J_c those
    // of J_F moved to c: v_c = v_F + w x r, r = R_OF c.
    const Vector3d r_load = O_X_F.linear() * F_c_load_;
    const Vector3d r_urdf = O_X_F.linear() * F_c_urdf_load_;
    const Vector3d g_O = m.gravity_O();
    for (int i = 0; i < kArmJoints; ++i) {
      const Vector3d v = O_J_F.col(i).head<3>();
      const Vector3d w = O_J_F.col(i).tail<3>();
      g_load_[i] = -(v + w.cross(r_load)).dot(load_mass_ * g_O) +
                   (v + w.cross(r_urdf)).dot(urdf_load_mass_ * g_O);
    }
    g_ += g_load_;
  }
}

void SimArm::beforeStep(TimeNs /*t_end*/) noexcept {
  const bool torque_control = mode_ == RobotMode::kMove;
  if (torque_control && active()) {
    if (received_) {
      missed_in_a_row_ = 0;
    } else if (++missed_in_a_row_ >= kMaxMissedCommands) {
      abortMotion(ArmError::communication_constraints_violation);
    }
    // else: FCI reuses the last torque.
  }
  if (torque_control && active()) {  // the success rate counts the cycles of a motion
    received_window_.set(static_cast<std::size_t>(window_pos_), received_);
    window_pos_ = (window_pos_ + 1) % 100;
    window_fill_ = std::min(window_fill_ + 1, 100);
  }
  const bool moving = mode_ == RobotMode::kMove;
  Vector7d tau_motor = Vector7d::Zero();
  if (config_.gravity_compensation) tau_motor += g_;
  if (config_.joint_friction) tau_motor += frictionTorque(dq_);
  if (moving) tau_motor += tau_d_;
  tau_motor = tau_motor.cwiseMax(-tau_max_).cwiseMin(tau_max_);
  // Link-side torque: what the motor gives minus what friction in the gear takes.
  tau_link_ = config_.joint_friction ? Vector7d(tau_motor - frictionTorque(dq_)) : tau_motor;
  // Gaz et al.'s friction, behind the torque sensor: it brakes the link, tau_J does not see it.
  tau_f_link_ = config_.link_friction ? frictionTorque(dq_) : Vector7d::Zero();
  world_.setArmJointTorque(arm_, tau_link_ - tau_f_link_);
  world_.setArmBrakes(arm_,
                      moving ? Vector7d::Zero() : Vector7d(config_.brake_torque_factor * tau_max_));
  tau_d_prev_ = moving ? tau_d_ : Vector7d::Zero();
  received_ = false;
}

void SimArm::afterStep(TimeNs t_end) noexcept {
  q_prev_ = q_;
  dq_prev_ = dq_;
  world_.armJointState(arm_, q_, dq_);
  Vector7d tau_brake, tau_cap;
  world_.armBrakeTorque(arm_, tau_brake);
  world_.armVelocityCapTorque(arm_, tau_cap);
  tau_J_prev_ = tau_J_;
  // The joint torque sensor sits after motor, gear (with the URDF's viscous damping, which the
  // world applies), brake and the drive's velocity limit: it sees all of them.
  tau_J_ = tau_link_ - damping_.cwiseProduct(dq_prev_) + tau_brake + tau_cap;

  // External torque as the real robot estimates it: measured torque minus the model's
  // prediction, evaluated where this step started.
  const Vector7d ddq = (dq_ - dq_prev_) / kStepS;
  ddq_filtered_ += lowpassGain(config_.ddq_cutoff_hz) * (ddq - ddq_filtered_);
  // One Newton-Euler pass of the model's chain gives M ddq + C dq + g at once, where the mass
  // matrix and the Coriolis vector separately would cost two.
  Vector7d tau_model;
  model_->inverseDynamics(*data_, q_prev_, dq_prev_, ddq_filtered_, tau_model);
  // The model the robot estimates with carries the load set (g_load_ is still that of q_prev).
  const Vector7d tau_ext = tau_J_ - tau_model - g_load_;
  tau_ext_filtered_ += lowpassGain(config_.tau_ext_cutoff_hz) * (tau_ext - tau_ext_filtered_);

  updateModel();
  // O_F_ext_hat_K = (J^T)^+ tau_ext = (J J^T)^-1 J tau_ext; zero near singularities, as
  // libfranka's reads.
  // (LDLT's smallest pivot stands in for the smallest eigenvalue of J J^T: both vanish together
  // at a singularity, and the pivot comes free with the factorisation.)
  const controllers::Matrix6d JJt = O_J_EE_ * O_J_EE_.transpose();
  const Eigen::LDLT<controllers::Matrix6d> ldlt(JJt);
  if (ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > 1e-6) {
    O_F_ext_ = ldlt.solve(O_J_EE_ * tau_ext_filtered_);
  } else {
    O_F_ext_.setZero();
  }
  const Eigen::Matrix3d R_EO = O_X_EE_.linear().transpose();
  K_F_ext_.head<3>() = R_EO * O_F_ext_.head<3>();
  K_F_ext_.tail<3>() = R_EO * O_F_ext_.tail<3>();

  // Collision behaviour (setCollisionBehavior): contact flags always, reflexes in a motion.
  const controllers::CollisionThresholds& th = config_.thresholds;
  bool joint_reflex = false, cartesian_reflex = false;
  std::array<bool, 7> joint_contact{};
  std::array<bool, 6> cartesian_contact{};
  for (std::size_t i = 0; i < 7; ++i) {
    const double t = std::abs(tau_ext_filtered_[static_cast<int>(i)]);
    joint_contact[i] = t > th.lower_torque[i];
    if (t > th.upper_torque[i] && mode_ == RobotMode::kMove) {
      joint_reflex = true;
      joint_collision_[i] = true;
    }
  }
  for (std::size_t i = 0; i < 6; ++i) {
    const double f = std::abs(O_F_ext_[static_cast<int>(i)]);
    cartesian_contact[i] = f > th.lower_force[i];
    if (f > th.upper_force[i] && mode_ == RobotMode::kMove) {
      cartesian_reflex = true;
      cartesian_collision_[i] = true;
    }
  }
  if (joint_reflex) abortMotion(ArmError::joint_reflex);
  if (cartesian_reflex) abortMotion(ArmError::cartesian_reflex);
  // Velocity limit: the drive's cap acted (the joint would have passed dq_max in this step), or
  // a push from outside beat it. Either ends the motion, as joint_velocity_violation does.
  if (mode_ == RobotMode::kMove &&
      ((tau_cap.cwiseAbs().array() > 1e-9).any() ||
       (dq_.cwiseAbs().array() > dq_max_.array() * (1.0 + 1e-9)).any())) {
    abortMotion(ArmError::joint_velocity_violation);
  }
  // Position limits: FCI stops a motion whose joint reaches its limit. The hard stop sits at the
  // URDF's limit (the same figures for the fixtures' Panda); if it acted in this step, the
  // joint would have passed it, so that counts as reaching it too.
  if (mode_ == RobotMode::kMove && config_.joint_position_limits) {
    Vector7d tau_stop;
    world_.armLimitTorque(arm_, tau_stop);
    bool reached = (tau_stop.cwiseAbs().array() > 1e-9).any();
    for (int i = 0; i < kArmJoints; ++i) {
      const auto j = static_cast<std::size_t>(i);
      reached = reached || q_[i] >= kFciQMax[j] || q_[i] <= kFciQMin[j];
    }
    if (reached) abortMotion(ArmError::joint_position_limits_violation);
  }
  if (mode_ == RobotMode::kMove && finish_after_step_) {
    mode_ = RobotMode::kIdle;  // motion_finished: the loop ends, the arm holds
    finish_after_step_ = false;
    tau_d_.setZero();
  }

  // Automatic error recovery: first at rest, then the recovery itself.
  if (mode_ == RobotMode::kAutomaticErrorRecovery) {
    if (dq_.cwiseAbs().maxCoeff() < config_.rest_velocity) {
      rest_time_s_ += kStepS;
    } else {
      rest_time_s_ = 0.0;
    }
    if (rest_time_s_ >= config_.recovery_duration_s - 0.5 * kStepS) {
      current_errors_.clear();
      joint_collision_.fill(false);
      cartesian_collision_.fill(false);
      tau_d_.setZero();
      tau_d_prev_.setZero();
      missed_in_a_row_ = 0;
      resetEstimator();
      mode_ = RobotMode::kIdle;
    }
  }

  state_.joint_contact = joint_contact;
  state_.cartesian_contact = cartesian_contact;
  fillState(t_end);
}

void SimArm::fillState(TimeNs t) noexcept {
  controllers::ArmState& s = state_;
  for (int i = 0; i < kArmJoints; ++i) {
    const auto j = static_cast<std::size_t>(i);
    s.q[j] = q_[i];
    s.dq[j] = dq_[i];
    s.tau_J[j] = tau_J_[i];
    s.dtau_J[j] = (tau_J_[i] - tau_J_prev_[i]) / kStepS;
    s.tau_J_d[j] = tau_d_[i];
    s.tau_ext_hat_filtered[j] = tau_ext_filtered_[i];
  }
  Eigen::Map<Eigen::Matrix4d>(s.O_T_EE.data()) = O_X_EE_.matrix();  // column-major, as libfranka
  for (int i = 0; i < 6; ++i) {
    s.O_F_ext_hat_K[static_cast<std::size_t>(i)] = O_F_ext_[i];
    s.K_F_ext_hat_K[static_cast<std::size_t>(i)] = K_F_ext_[i];
  }
  s.joint_collision = joint_collision_;
  s.cartesian_collision = cartesian_collision_;
  s.current_errors = current_errors_;
  s.last_motion_errors = last_motion_errors_;
  s.control_command_success_rate =
      window_fill_ > 0 ? static_cast<double>(received_window_.count()) / window_fill_ : 0.0;
  s.robot_mode = mode_;
  s.time = t;
}

}  // namespace hil::sim
