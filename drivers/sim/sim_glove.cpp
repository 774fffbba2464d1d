#include "drivers/sim/sim_glove.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hil::sim {

using controllers::kFingers;
using controllers::kGloveJointsPerFinger;
using drivers::Status;

namespace {
double unitInterval(double x) noexcept { return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.0; }
}  // namespace

SimGlove::SimGlove(World& world, std::string name, SimGloveConfig config)
    : Glove(std::move(name)), world_(world), config_(config), rng_(config.seed) {
  if (config_.period <= 0 || config_.period % kStepNs != 0) {
    throw std::invalid_argument("SimGlove: period must be a positive multiple of 1 ms");
  }
  if (!(config_.noise_rad >= 0.0)) throw std::invalid_argument("SimGlove: noise_rad < 0");
}

SimGlove::~SimGlove() {
  if (hooked_) world_.removeStepHook(*this);
}

void SimGlove::onConfigure() {
  world_.addStepHook(*this);
  hooked_ = true;
  sample(world_.time());  // a glove that is on has a reading at once
}

void SimGlove::onActivate() {
  // Re-synchronise the held command to what the glove measures: brakes stay as they are.
  command_.brake = state_.brake_engaged;
}

void SimGlove::onShutdown() noexcept {
  if (hooked_) world_.removeStepHook(*this);
  hooked_ = false;
}

void SimGlove::setHumanFlexion(const Flexion& flexion_0_to_1) noexcept {
  for (std::size_t f = 0; f < kFingers; ++f) human_[f] = unitInterval(flexion_0_to_1[f]);
}

void SimGlove::setHumanSpread(double spread_0_to_1) noexcept {
  spread_ = unitInterval(spread_0_to_1);
}

void SimGlove::afterStep(TimeNs t_end) noexcept {
  if (t_end % config_.period == 0) sample(t_end);
}

void SimGlove::sample(TimeNs t) noexcept {
  for (std::size_t f = 0; f < kFingers; ++f) {
    const bool engage = command_.brake[f];
    if (engage && !state_.brake_engaged[f]) {
      // The brake locks where the finger is at this sample (it was free until now, so that is
      // the human's flexion).
      brake_limit_[f] = human_[f];
    }
    state_.brake_engaged[f] = engage;
    flexion_[f] = engage ? std::min(human_[f], brake_limit_[f]) : human_[f];
  }
  for (std::size_t f = 0; f < kFingers; ++f) {
    const double s = flexion_[f];
    const double abduction =
        f == 0 ? s * config_.thumb_opposition_max : spread_ * config_.spread_max;
    const std::array<double, kGloveJointsPerFinger> ideal{
        abduction, s * config_.flex_max, s * config_.flex_max, s * config_.dip_max};
    for (std::size_t j = 0; j < kGloveJointsPerFinger; ++j) {
      const double noise = config_.noise_rad > 0.0 ? config_.noise_rad * rng_.normal() : 0.0;
      state_.angle[f * kGloveJointsPerFinger + j] = ideal[j] + noise;
    }
  }
  state_.time = t;
}

Status SimGlove::doRead(TimeNs /*now*/, controllers::GloveState& state) {
  state = state_;
  return Status::Ok();
}

Status SimGlove::doWrite(TimeNs /*now*/, const controllers::GloveCommand& command) {
  command_ = command;
  return Status::Ok();
}

}  // namespace hil::sim
