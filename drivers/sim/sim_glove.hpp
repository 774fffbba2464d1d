// SimGlove: the operator's SenseGlove DK1 worn by a modelled human, in lockstep with the World.
//
// The human sets a desired flexion per finger (0 = hand open and flat, 1 = fist) and a finger
// spread; the glove samples every `period` (200 Hz: no DK1 figure is published, devices.md
// section 3; the Nova's 200 Hz is the closest one) on the world's steps, and reports 20 angles
// in controllers/hand_mapping.hpp's layout, index f * 4 + j:
//
//   j = 0  abduction:  thumb  flexion * thumb_opposition_max (a closing thumb opposes);
//                      others spread * spread_max
//   j = 1  flex1 (MCP; thumb CMC)   flexion * flex_max
//   j = 2  flex2 (PIP; thumb MCP)   flexion * flex_max
//   j = 3  flex3 (DIP; thumb IP)    flexion * dip_max
//
// with the defaults equal to the human ranges svhHandMapping()/sihHandMapping() calibrate
// against, so flexion 1 closes every hand channel fully and 0 opens it. Each angle carries
// seeded Gaussian noise (sim::Rng, the same on every platform).
//
// Brakes (GloveCommand, latched until replaced, as SGCore's are): a brake commanded by write()
// engages at the next sample; from that sample on the finger cannot flex beyond the flexion it
// had there (it may open; the limit stays where the brake engaged until it is released). So
// flexion stops within one sample of the command. GloveState::brake_engaged reports them.
//
// Real-time: setHumanFlexion, setHumanSpread, flexion, read, write and the step hook are
// noexcept and allocation-free. The World must outlive the glove.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "drivers/glove.hpp"
#include "drivers/sim/rng.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {

struct SimGloveConfig {
  double noise_rad{0.002};   ///< std dev of each reported angle [rad] (0: noiseless)
  std::uint64_t seed{1};     ///< noise seed (sim::Rng)
  TimeNs period{5'000'000};  ///< sampling period [ns], a multiple of the 1 ms step (200 Hz)
  double flex_max{1.5708};   ///< [rad] MCP and PIP flexion at flexion 1 (90 degrees)
  double dip_max{1.2217};    ///< [rad] DIP flexion at flexion 1 (70 degrees)
  double thumb_opposition_max{1.0472};  ///< [rad] thumb abduction at thumb flexion 1 (60 deg)
  double spread_max{0.3491};            ///< [rad] finger abduction at spread 1 (20 degrees)
};

class SimGlove final : public drivers::Glove, private StepHook {
 public:
  using Flexion = std::array<double, controllers::kFingers>;

  /// @throws std::invalid_argument for a period that is not a positive multiple of 1 ms or a
  ///         negative noise.
  SimGlove(World& world, std::string name, SimGloveConfig config);
  ~SimGlove() override;

  /// Real-time. The human's desired flexion per finger (thumb..pinky), clamped to [0, 1]; a
  /// NaN counts as 0 (open). Takes effect at the next sample.
  void setHumanFlexion(const Flexion& flexion_0_to_1) noexcept;
  /// Real-time. The human's finger spread, 0 (together) to 1; clamped like the flexion.
  void setHumanSpread(double spread_0_to_1) noexcept;
  /// Real-time. The flexion the fingers actually have at the last sample (after the brakes),
  /// noiseless, 0..1.
  [[nodiscard]] const Flexion& flexion() const noexcept { return flexion_; }
  /// Real-time. What the human asks for (before the brakes).
  [[nodiscard]] const Flexion& humanFlexion() const noexcept { return human_; }
  /// Real-time. The flexion limit of an engaged brake (undefined while released).
  [[nodiscard]] double brakeLimit(std::size_t finger) const noexcept {
    return brake_limit_[finger < controllers::kFingers ? finger : 0];
  }
  [[nodiscard]] const SimGloveConfig& config() const noexcept { return config_; }

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onShutdown() noexcept override;
  [[nodiscard]] drivers::Status doRead(TimeNs now, controllers::GloveState& state) override;
  [[nodiscard]] drivers::Status doWrite(TimeNs now,
                                        const controllers::GloveCommand& command) override;

 private:
  void beforeStep(TimeNs /*t_end*/) noexcept override {}
  void afterStep(TimeNs t_end) noexcept override;
  void sample(TimeNs t) noexcept;

  World& world_;
  SimGloveConfig config_;
  bool hooked_{false};
  Flexion human_{};
  double spread_{0.0};
  Flexion flexion_{};
  std::array<double, controllers::kFingers> brake_limit_{};
  controllers::GloveCommand command_{};
  controllers::GloveState state_{};
  Rng rng_;
};

}  // namespace hil::sim
