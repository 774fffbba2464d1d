// The glove behind the SGCore stand-in (SenseGlove.h here): a simulated DK1 (hil::sim::SimGlove
// in its World) that SenseGlove::GetSenseGlove finds by handedness while "SenseCom runs". Test
// support only, not part of SGCore's API.
//
// The driver's worker thread calls into SGCore while the test steps the world, so every access
// to the World and the SimGlove goes through step() / the SDK calls, under one mutex.
// GetSensorData reports the SimGlove's newest angles as floats; SG_FFBCmd levels > 0 engage
// the SimGlove's (on/off) brake of that finger.
//
// Paced mode (the second constructor): the glove lives in a world that someone else steps (the
// bench's world loop, as SenseCom serves a glove that moves on its own). That loop pumps the
// device: pumpCommands() before a step applies the newest brake levels, pump() after it
// publishes the glove's state. The driver's worker reads and writes through a triple buffer
// and one atomic word: nothing on the loop waits for the driver, as nothing on a real bench
// waits for SenseCom.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <vector>

#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/world.hpp"
#include "hil/runtime/triple_buffer.hpp"

namespace sgcore_shim {

class SimGloveDevice {
 public:
  /// Configures and activates `glove`. World and glove must outlive this.
  SimGloveDevice(hil::sim::World& world, hil::sim::SimGlove& glove, bool right_handed);
  ~SimGloveDevice();
  /// Paced mode: `glove` is configured, activated and stepped by its owner (file comment).
  SimGloveDevice(const hil::sim::World& world, hil::sim::SimGlove& glove, bool right_handed,
                 bool paced);
  SimGloveDevice(const SimGloveDevice&) = delete;
  SimGloveDevice& operator=(const SimGloveDevice&) = delete;

  /// Whether DeviceList::SenseCommRunning() says yes (default true).
  static void setSenseComRunning(bool running);
  static bool senseComRunning();

  /// Steps the world `n` times (under the device's lock).
  void step(int n = 1);
  /// Sets the human's flexion (under the lock).
  void setHumanFlexion(const hil::sim::SimGlove::Flexion& flexion);
  /// The glove's state as the simulated device has it (under the lock).
  hil::controllers::GloveState simState();

  /// The levels of the last SendHaptics, and how many were sent.
  std::array<int, 5> lastLevels();
  int hapticsReceived();
  /// Fault injection: GetSensorData fails (a glove that stopped sending).
  void setSilent(bool silent);

  // ---- paced mode: the world loop (real-time) -------------------------------------------------
  void pumpCommands() noexcept;
  void pump() noexcept;

  // ---- used by the stand-in's SenseGlove -----------------------------------------------------
  bool shimGetSensorData(std::vector<std::vector<float>>& angles);
  bool shimSendLevels(const std::array<int, 5>& levels);
  bool right_handed;

 private:
  std::mutex mutex_;
  const hil::sim::World& world_;
  hil::sim::World* stepped_world_{nullptr};  // unpaced: the world step() steps
  hil::sim::SimGlove& glove_;
  std::array<int, 5> levels_{};
  int haptics_{0};
  bool silent_{false};
  // Paced mode.
  bool paced_{false};
  hil::runtime::TripleBuffer<hil::controllers::GloveState> states_;
  std::atomic<std::uint32_t> brake_word_{0};  // bit f: finger f's brake; bit 31: a new command
  std::atomic<bool> paced_silent_{false};
};

}  // namespace sgcore_shim
