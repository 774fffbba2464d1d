// The SGCore stand-in's implementation (see SenseGlove.h and sim_glove_device.hpp here).
#include <algorithm>
#include <atomic>
#include <vector>

#include "DeviceList.h"
#include "SG_FFBCmd.h"
#include "SG_SensorData.h"
#include "SenseGlove.h"
#include "tests/support/sgcore_shim/sim_glove_device.hpp"

namespace {

std::atomic<bool> g_sensecom_running{true};
std::mutex g_devices_mutex;
std::vector<sgcore_shim::SimGloveDevice*> g_devices;

}  // namespace

namespace sgcore_shim {

SimGloveDevice::SimGloveDevice(hil::sim::World& world, hil::sim::SimGlove& glove, bool right)
    : right_handed(right), world_(world), stepped_world_(&world), glove_(glove) {
  glove_.configure();
  glove_.activate();
  std::lock_guard lock(g_devices_mutex);
  g_devices.push_back(this);
}

SimGloveDevice::SimGloveDevice(const hil::sim::World& world, hil::sim::SimGlove& glove, bool right,
                               bool /*paced*/)
    : right_handed(right), world_(world), glove_(glove), paced_(true) {
  std::lock_guard lock(g_devices_mutex);
  g_devices.push_back(this);
}

void SimGloveDevice::pumpCommands() noexcept {
  const std::uint32_t word = brake_word_.exchange(0, std::memory_order_acq_rel);
  if ((word & (1U << 31)) == 0) return;
  hil::controllers::GloveCommand c;
  for (std::size_t f = 0; f < 5; ++f) c.brake[f] = (word & (1U << f)) != 0;
  (void)glove_.write(world_.time(), c);
}

void SimGloveDevice::pump() noexcept {
  (void)glove_.read(world_.time(), states_.back());
  states_.publish();
}

SimGloveDevice::~SimGloveDevice() {
  std::lock_guard lock(g_devices_mutex);
  g_devices.erase(std::remove(g_devices.begin(), g_devices.end(), this), g_devices.end());
}

void SimGloveDevice::setSenseComRunning(bool running) { g_sensecom_running.store(running); }
bool SimGloveDevice::senseComRunning() { return g_sensecom_running.load(); }

void SimGloveDevice::step(int n) {
  std::lock_guard lock(mutex_);
  for (int i = 0; i < n && stepped_world_; ++i) stepped_world_->step();
}

void SimGloveDevice::setHumanFlexion(const hil::sim::SimGlove::Flexion& flexion) {
  std::lock_guard lock(mutex_);
  glove_.setHumanFlexion(flexion);
}

hil::controllers::GloveState SimGloveDevice::simState() {
  std::lock_guard lock(mutex_);
  hil::controllers::GloveState s;
  (void)glove_.read(world_.time(), s);
  return s;
}

std::array<int, 5> SimGloveDevice::lastLevels() {
  std::lock_guard lock(mutex_);
  return levels_;
}

int SimGloveDevice::hapticsReceived() {
  std::lock_guard lock(mutex_);
  return haptics_;
}

void SimGloveDevice::setSilent(bool silent) {
  paced_silent_.store(silent);  // paced: the world loop's fault action, which must not wait
  if (paced_) return;
  std::lock_guard lock(mutex_);
  silent_ = silent;
}

bool SimGloveDevice::shimGetSensorData(std::vector<std::vector<float>>& angles) {
  std::lock_guard lock(mutex_);  // the driver's worker is this path's one caller
  if (silent_) return false;
  hil::controllers::GloveState s;
  if (paced_) {
    if (paced_silent_.load()) return false;
    (void)states_.fetch();
    s = states_.front();
  } else {
    (void)glove_.read(world_.time(), s);
  }
  angles.assign(5, std::vector<float>(4, 0.0f));
  for (std::size_t f = 0; f < 5; ++f) {
    for (std::size_t j = 0; j < 4; ++j) angles[f][j] = static_cast<float>(s.angle[f * 4 + j]);
  }
  return true;
}

bool SimGloveDevice::shimSendLevels(const std::array<int, 5>& levels) {
  std::lock_guard lock(mutex_);
  levels_ = levels;
  ++haptics_;
  if (paced_) {
    std::uint32_t word = 1U << 31;
    for (std::size_t f = 0; f < 5; ++f) word |= levels[f] > 0 ? 1U << f : 0U;
    brake_word_.store(word, std::memory_order_release);
    return true;
  }
  hil::controllers::GloveCommand c;
  for (std::size_t f = 0; f < 5; ++f) c.brake[f] = levels[f] > 0;
  return glove_.write(world_.time(), c).ok();
}

}  // namespace sgcore_shim

namespace SGCore {

bool DeviceList::SenseCommRunning() { return g_sensecom_running.load(); }

namespace Haptics {
SG_FFBCmd::SG_FFBCmd(int thumb, int index, int middle, int ring, int pinky)
    : levels_{thumb, index, middle, ring, pinky} {
  for (int& l : levels_) l = std::clamp(l, 0, 100);  // SGCore validates into its range too
}
}  // namespace Haptics

namespace SG {

SG_SensorData::SG_SensorData() = default;
SenseGlove::SenseGlove() = default;
SenseGlove::~SenseGlove() = default;

bool SenseGlove::GetSensorData(SG_SensorData& sensorData) {
  return device_ && device_->shimGetSensorData(sensorData.sensorAngles);
}

bool SenseGlove::SendHaptics(Haptics::SG_FFBCmd ffbCmd) {
  if (!device_) return false;
  std::array<int, 5> levels{};
  for (int f = 0; f < 5; ++f) levels[static_cast<std::size_t>(f)] = ffbCmd.shimLevel(f);
  return device_->shimSendLevels(levels);
}

bool SenseGlove::StopFeedback() { return device_ && device_->shimSendLevels({0, 0, 0, 0, 0}); }

bool SenseGlove::GetSenseGlove(bool rightHanded, SenseGlove& glove) {
  if (!g_sensecom_running.load()) return false;
  std::lock_guard lock(g_devices_mutex);
  for (sgcore_shim::SimGloveDevice* d : g_devices) {
    if (d->right_handed == rightHanded) {
      glove.device_ = d;
      return true;
    }
  }
  return false;
}

}  // namespace SG
}  // namespace SGCore
