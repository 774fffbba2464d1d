// A bench around one FCI arm driver (FciArm over the libfranka stand-in, backed by a simulated
// Panda) that the bench-clocked tests can step one cycle at a time.
//
// The driver is self-clocked: its loop (runSelfClocked) runs on a thread of its own and calls
// onCycle once per 1 ms state. This rig parks that thread inside onCycle; cycle() lets it go
// and waits until it is parked in the next onCycle. So everything the test thread does between
// two cycle() calls (read, write, recovery requests, pushes on the world) happens inside one
// libfranka callback, exactly where a controller on the real arm runs, and the world never
// moves while the test looks at it. Before configure() there is no loop: cycle() steps the
// world directly (the robot is on, no client is connected).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "drivers/fci/franka_api.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "tests/arm_conformance.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"

namespace hil::test {

using controllers::TimeNs;

inline sim::WorldDescription fciRigWorld() {
  sim::WorldDescription d;
  sim::AssemblyDescription a;
  a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
  d.assemblies.push_back(a);
  return d;
}

class FciArmRig final : public ArmRig, public drivers::CycleSink {
 public:
  static constexpr const char* kAddress = "172.16.0.2";

  explicit FciArmRig(std::string uri = std::string("fci://") + kAddress,
                     sim::SimArmConfig sim_config = {})
      : world_(fciRigWorld()),
        sim_arm_(world_, "robot/panda", sim_config),
        robot_(world_, sim_arm_),
        arm_(std::make_unique<drivers::fci::FciArm>("fci/panda",
                                                    drivers::fci::FciArmConfig{uri, {}})) {
    robot_.registerAt(kAddress);
  }
  ~FciArmRig() override { close(); }

  drivers::Arm& arm() override { return *arm_; }
  drivers::fci::FciArm& fci() { return *arm_; }
  franka_shim::SimRobot& robot() { return robot_; }
  sim::World& world() { return world_; }
  sim::SimArm& simArm() { return sim_arm_; }

  void cycle() override {
    if (!loop_.joinable()) {
      if (arm_->lifecycle() == drivers::Lifecycle::kUnconfigured) {
        world_.step();
        return;
      }
      loop_ = std::thread([this] {
        arm_->runSelfClocked(*this);
        std::lock_guard lock(m_);
        loop_done_ = true;
        cv_.notify_all();
      });
      waitForEntry(0);
      return;
    }
    std::unique_lock lock(m_);
    if (loop_done_) return;
    const std::uint64_t n = entered_;
    release_ = true;
    cv_.notify_all();
    lock.unlock();
    waitForEntry(n);
  }

  TimeNs now() override { return world_.time(); }

  void pushEndEffector(const std::array<double, 3>& f_O) override {
    const sim::Vector3d p_W = world_.pose(world_.body("hand_frame")).translation();
    world_.applyExternalForce(world_.body("hand_base"), sim::Vector3d(f_O[0], f_O[1], f_O[2]), p_W);
  }

  /// Cycles the loop has delivered so far.
  std::uint64_t cyclesEntered() {
    std::lock_guard lock(m_);
    return entered_;
  }
  bool loopEnded() {
    std::lock_guard lock(m_);
    return loop_done_;
  }

  /// Called on the loop thread inside every cycle, before it parks (tests hook in here).
  std::function<void()> on_loop_thread;

  /// Stops the loop (the driver returns from runSelfClocked) and joins it.
  void close() {
    if (!loop_.joinable()) return;
    arm_->stopSelfClocked();
    {
      std::lock_guard lock(m_);
      closing_ = true;
      cv_.notify_all();
    }
    loop_.join();
  }

 private:
  void onCycle(TimeNs /*now*/, TimeNs dt) noexcept override {
    last_dt_ = dt;
    if (on_loop_thread) on_loop_thread();
    std::unique_lock lock(m_);
    ++entered_;
    cv_.notify_all();
    cv_.wait(lock, [this] { return release_ || closing_; });
    release_ = false;
  }

  void waitForEntry(std::uint64_t n) {
    std::unique_lock lock(m_);
    cv_.wait(lock, [&] { return entered_ > n || loop_done_; });
  }

 public:
  TimeNs last_dt_{-1};  ///< dt of the last onCycle [ns]

 private:
  sim::World world_;
  sim::SimArm sim_arm_;
  franka_shim::SimRobot robot_;
  std::unique_ptr<drivers::fci::FciArm> arm_;
  std::thread loop_;
  std::mutex m_;
  std::condition_variable cv_;
  std::uint64_t entered_{0};
  bool release_{false};
  bool closing_{false};
  bool loop_done_{false};
};

}  // namespace hil::test
