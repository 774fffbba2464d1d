// SimArm: a Panda in the Bullet world that behaves like the real arm behind FCI.
//
// What it reproduces (drivers/sim/README.md has the reasons and the numbers):
//  - write() takes tau_d *without* gravity; the device adds tau_g of its own ArmModel (arm plus
//    mounted load, built from the same URDF chain base -> EE), and, if enabled, compensation of
//    the published friction model: tau_c = tau_d + tau_f + tau_g, saturated at tau_max.
//  - |tau_d(k) - tau_d(k-1)| / 1 ms > 1000 Nm/s -> controller_torque_discontinuity.
//  - joint hard stops (Bullet joint limits); the drive's velocity cap at dq_max acting (the joint
//    would have passed it in this step), or |dq| > dq_max -> joint_velocity_violation, which
//    ends the motion like a reflex.
//  - joint position limits at FCI's published values (libfranka.md 5, kFciQMin / kFciQMax): a
//    joint that reaches one, or a hard stop (the URDF limits) that acts, in a motion ->
//    joint_position_limits_violation, which ends the motion like a reflex before the stop has
//    to hold the arm.
//  - tau_ext_hat_filtered = lowpass(tau_J - (M ddq + C dq + g)) (one Newton-Euler pass of the
//    same chain), ddq from the low-passed finite
//    difference of dq; O_F_ext_hat_K = (J_O^T)^+ tau_ext at the EE; thresholds as
//    setCollisionBehavior: contact flags between lower and upper, a reflex above upper.
//  - 20 consecutive cycles without write() -> communication_constraints_violation (the last
//    torque is reused meanwhile); control_command_success_rate over the last 100 cycles.
//  - a reflex brakes the arm; requestAutomaticErrorRecovery() waits until the arm is at rest,
//    then takes recovery_duration_s before commands are accepted again (mode kIdle).
//  - setUserStop(): kUserStopped, brakes, commands refused.
//  - setLoad(): the payload FCI's model carries. The arm starts as a station whose load was set
//    right: its model folds in what the URDF mounts beyond the flange (Desk's end effector
//    "none", the load that URDF's). setLoad replaces that load, as FCI's does: tau_g and the
//    external-torque estimate then use the new one, while the world still carries the URDF's
//    bodies, so a load set wrong moves the arm as it would move the real one.
//
// Clocking (Clocking::kBench): the arm is a StepHook of its World. Per 1 ms cycle:
//   arm.read(now, state) -> controller -> arm.write(now, command) -> world.step()
// write() only stores the torque; world.step() applies it for exactly one physics step, then
// the arm computes the state that the next read() returns (stamped with the step's end time).
// A cycle in kMove whose step runs without a write() since the last step counts as missed.
//
// The World must outlive the SimArm.
#pragma once

#include <array>
#include <bitset>
#include <memory>
#include <optional>
#include <string>

#include "controllers/arm_model.hpp"
#include "drivers/arm.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {

using controllers::ArmError;
using controllers::ArmErrors;
using controllers::RobotMode;

/// The Panda's joint position limits as FCI enforces them [rad] (libfranka.md 5, Franka's
/// "Limits for Panda"; the datasheet's ranges -166..166, -101..101, -166..166, -176..-4,
/// -166..166, -1..215, -166..166 deg round to them).
inline constexpr std::array<double, 7> kFciQMin{-2.8973, -1.7628, -2.8973, -3.0718,
                                                -2.8973, -0.0175, -2.8973};
inline constexpr std::array<double, 7> kFciQMax{2.8973, 1.7628, 2.8973, -0.0698,
                                                2.8973, 3.7525, 2.8973};

struct SimArmConfig {
  std::string base_link{"panda_link0"};  ///< the arm in the world, by its base link
  std::string ee_link;                   ///< EE = K frame; "" takes the world's (hand_frame)
  bool gravity_compensation{true};       ///< off: the arm falls (tests prove the model matters)
  /// Simulate the published joint friction (libfranka.md 5, phi1..phi3) and compensate it in
  /// tau_c as FCI does. Off by default: the ideal arm is easier to reason about.
  bool joint_friction{false};
  /// The Panda's joint friction as Gaz et al. identified it (IEEE RA-L 4(4), 2019, "Dynamic
  /// Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using
  /// Penalty-Based Optimization"): tau_f(dq) in their model tau_J = M ddq + C dq + g + tau_f of
  /// the *measured* joint torque, so it acts behind the torque sensor and the robot's torque
  /// control does not take it away: it brakes the link, tau_J still shows the torque before it,
  /// and tau_ext_hat carries it as a gravity-compensated Panda's does. This is what an operator
  /// moving the arm by hand with tau_d = 0 feels (paper, Fig. 7, "Panda").
  bool link_friction{false};
  double ddq_cutoff_hz{500.0};      ///< low-pass of the finite-difference ddq [Hz]
  double tau_ext_cutoff_hz{200.0};  ///< low-pass of tau_ext_hat (tau_ext_hat_filtered) [Hz]
  double recovery_duration_s{0.3};  ///< automatic error recovery once at rest [s]
  double rest_velocity{1e-3};       ///< |dq| below this on every joint is "at rest" [rad/s]
  double brake_torque_factor{2.0};  ///< brake holding torque = factor * tau_max per joint
  /// FCI's joint position limits (joint_position_limits_violation). Off only to test the hard
  /// stops behind them.
  bool joint_position_limits{true};
  controllers::CollisionThresholds thresholds{};
  /// The device's model, as deviceModel() builds it for this arm (shared: a bench that builds
  /// its arms' models from one parse per URDF hands it in); null: built at configure().
  std::shared_ptr<const controllers::ArmModel> model;
};

class SimArm final : public drivers::Arm, private StepHook {
 public:
  SimArm(World& world, std::string name, SimArmConfig config);
  ~SimArm() override;

  [[nodiscard]] drivers::Status requestAutomaticErrorRecovery() noexcept override;
  /// @throws std::invalid_argument unless 0 <= lower <= upper and all finite.
  void setCollisionBehavior(const controllers::CollisionThresholds& thresholds) override;
  /// Not real-time (parses the arm's URDF once, for the load it replaces). Before configure()
  /// the load is kept and applied there. @throws std::invalid_argument (checkArmLoad).
  void setLoad(const drivers::ArmLoad& load) override;

  /// Real-time. The user-stop button: kUserStopped and brakes while pressed; released -> kIdle
  /// (or kReflex if errors are pending).
  void setUserStop(bool pressed) noexcept;
  /// The Arm interface's user stop: setUserStop().
  [[nodiscard]] drivers::Status pressUserStop(bool pressed) noexcept override {
    setUserStop(pressed);
    return drivers::Status::Ok();
  }
  [[nodiscard]] bool userStopScriptable() const noexcept override { return true; }
  /// Real-time. Ends a running motion with `error`, as the arm's own checks do (flags in
  /// current and last-motion errors, kReflex, brakes): for checks that live on the robot's side
  /// of FCI but outside this model of it (an FCI server's motion-generator and communication
  /// checks, hil/devices/fci_server.hpp). Outside a motion it does nothing.
  void raiseReflex(ArmError error) noexcept;

  [[nodiscard]] ArmId armId() const noexcept { return arm_; }
  [[nodiscard]] const SimArmConfig& config() const noexcept { return config_; }
  /// The device's own model (configured only): chain base -> flange F with everything beyond
  /// folded in, gravity in O from the world. Shared and immutable; tests and the libfranka
  /// stand-in evaluate it with data of their own.
  [[nodiscard]] const std::shared_ptr<const controllers::ArmModel>& model() const;
  /// That model for `arm` of `world`, from its URDF parsed (the world's file for the arm). Its
  /// dynamics are the flange chain's, which differ in the last bits from those of a chain to
  /// the hand frame (the controllers'), so the device does not share the controllers' model.
  /// Not real-time. @throws controllers::ModelError
  [[nodiscard]] static controllers::ArmModel deviceModel(const World& world, ArmId arm,
                                                         const urdf::ModelInterface& urdf);

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onDeactivate() noexcept override;
  void onShutdown() noexcept override;
  [[nodiscard]] drivers::Status doRead(TimeNs now, controllers::ArmState& state) override;
  [[nodiscard]] drivers::Status doWrite(TimeNs now,
                                        const controllers::ArmCommand& command) override;

 private:
  void beforeStep(TimeNs t_end) noexcept override;
  void afterStep(TimeNs t_end) noexcept override;
  void abortMotion(ArmError error) noexcept;
  void updateModel() noexcept;
  void fillState(TimeNs t) noexcept;
  void resetEstimator() noexcept;
  [[nodiscard]] Vector7d frictionTorque(const Vector7d& dq) const noexcept;
  void applyLoad();

  World& world_;
  SimArmConfig config_;
  ArmId arm_;
  std::shared_ptr<const controllers::ArmModel> model_;
  std::optional<controllers::ArmData> data_;   ///< the device's workspace for model_
  controllers::FrameId ee_frame_{};            ///< the flange F, the model's tip
  Isometry3d F_X_EE_{Isometry3d::Identity()};  ///< EE in F (constant: the hand is rigid)
  Isometry3d X_OW_{Isometry3d::Identity()};    ///< the world in the arm's base O
  BodyId flange_body_;
  bool hooked_{false};
  Vector7d q_min_, q_max_, dq_max_, tau_max_, damping_;

  // Motion state.
  RobotMode mode_{RobotMode::kIdle};
  bool user_stop_{false};
  bool received_{false};           ///< a write() since the last step
  bool finish_after_step_{false};  ///< motion_finished was commanded
  int missed_in_a_row_{0};
  std::bitset<100> received_window_;  ///< 1 = command received in that cycle
  int window_fill_{0};
  int window_pos_{0};
  Vector7d tau_d_{Vector7d::Zero()};       ///< last accepted desired torque (tau_J_d) [Nm]
  Vector7d tau_d_prev_{Vector7d::Zero()};  ///< what the previous step applied [Nm]
  ArmErrors current_errors_;
  ArmErrors last_motion_errors_;
  std::array<bool, 7> joint_collision_{};
  std::array<bool, 6> cartesian_collision_{};
  double rest_time_s_{0.0};

  // Measured state and model at the current q (after the last step).
  Vector7d q_, dq_;
  Vector7d tau_link_{Vector7d::Zero()};    ///< link-side torque the last step applied [Nm]
  Vector7d tau_f_link_{Vector7d::Zero()};  ///< link_friction in the last step, behind tau_J [Nm]
  Vector7d tau_J_{Vector7d::Zero()}, tau_J_prev_{Vector7d::Zero()};  ///< [Nm]
  Vector7d g_;                                                       ///< tau_g(q) [Nm]
  controllers::Jacobian O_J_EE_;
  Isometry3d O_X_EE_;
  // Where the step just taken began: it integrated from there (semi-implicit Euler), so that
  // is where M ddq + C dq + g must be evaluated.
  Vector7d q_prev_, dq_prev_;
  Vector7d ddq_filtered_{Vector7d::Zero()};
  Vector7d tau_ext_filtered_{Vector7d::Zero()};
  Vector6d O_F_ext_{Vector6d::Zero()}, K_F_ext_{Vector6d::Zero()};

  // setLoad(): gravity of the load set minus that of the URDF's, each a point mass at its
  // centre of mass in F (the inertia does not enter gravity; the estimator ignores its change).
  std::optional<drivers::ArmLoad> load_;
  bool load_differs_{false};
  bool urdf_load_known_{false};
  double load_mass_{0.0}, urdf_load_mass_{0.0};                            ///< [kg]
  Vector3d F_c_load_{Vector3d::Zero()}, F_c_urdf_load_{Vector3d::Zero()};  ///< [m]
  Vector7d g_load_{Vector7d::Zero()};  ///< tau_g(load set) - tau_g(URDF's load) at q [Nm]

  controllers::ArmState state_;
};

}  // namespace hil::sim
