// SimHand: the avatar's Schunk SVH (9 channels) or Schunk SIH (5 channels) behind
// drivers::Hand, on an arm of the World, stepped in lockstep (a StepHook).
//
// Channels (drivers/sim/README.md, "Hands" has the tables and the reasons):
//   SVH: the SVH driver's channel table (drivers/svh/svh_protocol.hpp kChannelSpecs: names,
//        current limits, ranges = URDF upper limits); speed limits from the firmware's position
//        controller settings (dwmx [ticks/s] x ticks2rad).
//   SIH: 0 Thumb_Opposition, 1 Thumb_Flexion, 2 Index_Finger, 3 Middle_Finger,
//        4 Ring_Little_Finger (devices.md section 2's degrees of actuation, in the order of
//        controllers' sihHandMapping()), each 0..1.5708 rad.
//
// Per channel, every 1 ms step (the SVH's position loop period):
//   - the set point w ramps toward the commanded target at the channel's speed limit (the
//     firmware's set-point limiter, dwmx);
//   - the position q follows w at no more than that speed, unless the finger is blocked in the
//     direction it would move (below);
//   - the motor current is what the position controller drives: i = kp (w - q) plus the gear
//     friction of the motion (i_coulomb + i_viscous |dq| / dq_max, signed), saturated at
//     +-current_limit. Free motion draws at most i_coulomb + i_viscous (0.08 A by default,
//     below every brake threshold of hand_mapping.cpp); a blocked finger's w runs on, so its
//     current rises to the limit within kp^-1 i_limit of set-point travel and stays there.
//   - plus seeded Gaussian current noise (sim::Rng).
//
// Contact: every phalanx is a capsule pad along the finger's kinematic chain (the hand's 20
// joints for the SVH with the published couplings, 15 for the SIH), a kinematic rigid body
// placed in the world each step from the hand frame's pose and the channel positions
// (group kFingerSensorFilterGroup: never paired with arm links or other pads).
//   - Dynamic objects: the pad presses on them through the solver (its compliance and
//     friction from the config). The impulses on each pad give every channel its load torque
//     (virtual work over the joints proximal to the pad) and the wrench the hand passes on to
//     its arm in the next step (so the F/T sensor reads hand + held object). Under load the
//     finger steps quasi-statically, d = (k_tau i + tau_ext) / (k_tau kp): it stops where the
//     motor's k_tau i balances the load (the current reads the load) and stalls at the current
//     limit; self-locking gears: a load never drives a finger back.
//   - Static parts and kinematic movers (no solver rows against a kinematic pad): a contact
//     closer than `touch_distance` on a phalanx blocks each channel that drives a joint
//     proximal to it in the direction that moves the contact point into the part; the channel
//     may still open. Blocked, the set point runs on, so the current rises to the limit.
// drivers/sim/README.md ("Hands") has the numbers and what holds.
//
// Homing: configure() homes at once (the real hand's per-channel drive to the hard stop,
// up to 10 s each, is not spent in simulated time): the hand reports homed and the SVH's
// channels start at their idle positions (home settings' idle offset), the SIH's at 0.
// activate() holds the measured position.
//
// Fault injection: setConnected(false) freezes the state; read() then reports kDisconnected
// once `timeout` has passed since the last fresh state (100 ms, as the SVH driver's).
//
// Real-time: read, write, the step hook and every accessor are noexcept and allocation-free
// after warm-up (Bullet allocates once when a capsule first meets a compound body). The World
// must outlive the hand.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>

#include "drivers/hand.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {

struct SimHandConfig {
  enum class Kind : std::uint8_t {
    kSvh,  ///< Schunk SVH, 9 channels, 20 joints
    kSih,  ///< Schunk SIH, 5 channels, 15 joints
  };
  Kind kind{Kind::kSvh};
  /// The arm whose hand this is (its `*hand_frame` carries the fingers), scoped. A `left_`
  /// prefix mirrors the finger geometry (thumb on the other side of the palm).
  std::string arm_base_link{"avatar/right_panda_link0"};
  std::uint64_t seed{1};            ///< current-noise seed (sim::Rng)
  double current_noise_std{0.002};  ///< [A] white noise on each reported current
  double current_coulomb{0.03};     ///< [A] gear friction while a channel moves
  double current_viscous{0.05};     ///< [A] extra current at the speed limit
  double touch_distance{5e-4};      ///< [m] a phalanx closer than a static part is blocked
  /// The phalanges' pads (dynamic objects only; drivers/sim/README.md "Hands" has the reasons):
  double pad_friction{1.0};      ///< [-] rubber-like; Bullet multiplies it with the object's
  double pad_stiffness{3000.0};  ///< [N/m] contact compliance of a pad
  double pad_damping{30.0};      ///< [N s/m]
  TimeNs timeout{100'000'000};   ///< no fresh state -> kDisconnected [ns]
  bool start_at_idle{true};      ///< SVH: start homed at the idle positions (else at 0)
};

/// One simulated channel's constants (beside HandChannelInfo's name, range and current limit).
struct SimHandChannelModel {
  double speed_max{0.0};  ///< [rad/s] set-point and position rate limit
  double kp{0.0};         ///< [A/rad] position controller gain (current per rad of error)
  double idle{0.0};       ///< [rad] position after homing
  double k_tau{0.0};      ///< [Nm/A] channel torque per motor current
};

class SimHand final : public drivers::Hand, private StepHook {
 public:
  /// @throws std::invalid_argument for a bad config; the arm is looked up at configure().
  SimHand(World& world, std::string name, SimHandConfig config);
  ~SimHand() override;

  [[nodiscard]] std::size_t channelCount() const noexcept override;
  [[nodiscard]] drivers::HandChannelInfo channel(std::size_t index) const noexcept override;
  [[nodiscard]] const SimHandChannelModel& channelModel(std::size_t index) const noexcept;
  [[nodiscard]] const SimHandConfig& config() const noexcept { return config_; }

  /// Real-time fault injection: cut (false) or restore the hand's link.
  void setConnected(bool connected) noexcept { connected_ = connected; }

  // --- diagnostics (real-time) ---
  /// Whether the channel was blocked in its closing (+) or opening (-) direction in the last
  /// step.
  [[nodiscard]] bool blockedClosing(std::size_t channel) const noexcept;
  [[nodiscard]] bool blockedOpening(std::size_t channel) const noexcept;
  /// The channel's ramped set point w [rad].
  [[nodiscard]] double setPoint(std::size_t channel) const noexcept;
  /// Number of finger joints (20 SVH, 15 SIH) and their positions [rad] from the channels
  /// through the couplings, in the order of jointName().
  [[nodiscard]] std::size_t jointCount() const noexcept;
  [[nodiscard]] double jointPosition(std::size_t joint) const noexcept;
  [[nodiscard]] std::string_view jointName(std::size_t joint) const noexcept;
  /// Fingertip position in W [m] (finger 0 = thumb .. 4; the SIH's ring and little share a
  /// channel but have their own tips).
  [[nodiscard]] Vector3d fingertip_W(std::size_t finger) const noexcept;

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onShutdown() noexcept override;
  [[nodiscard]] drivers::Status doRead(TimeNs now, controllers::HandState& state) override;
  [[nodiscard]] drivers::Status doWrite(TimeNs now,
                                        const controllers::HandCommand& command) override;

 private:
  void beforeStep(TimeNs t_end) noexcept override;
  void afterStep(TimeNs t_end) noexcept override;

  struct Impl;
  World& world_;
  SimHandConfig config_;
  std::unique_ptr<Impl> impl_;
  bool connected_{true};
};

}  // namespace hil::sim
