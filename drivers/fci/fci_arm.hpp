// FciArmT: the arm interface (drivers/arm.hpp) over libfranka 0.9's franka::Robot, self-clocked.
//
// The class is a template over a bundle of libfranka's types (`Franka`, see franka_api.hpp) so
// that this file includes nothing of libfranka: the real driver instantiates it with libfranka's
// own types (drivers/fci/fci_arm.cpp, built only when CMake finds libfranka 0.9), and the tests
// instantiate the very same code with an API-shaped stand-in for libfranka
// (tests/support/franka_shim/). Every libfranka call below is one that 0.9.x documents:
//   Robot(address, RealtimeConfig)                    configure()
//   Robot::readOnce()                                 configure(), after an aborted motion
//   Robot::read(bool(const RobotState&))              the loop while no motion runs
//   Robot::control(Torques(const RobotState&, Duration), limit_rate, cutoff_frequency)
//                                                     the loop while a motion runs
//   Robot::setCollisionBehavior(lower/upper torque [7], lower/upper force [6])
//   Robot::setLoad(load_mass, F_x_Cload [3], load_inertia [9])
//   Robot::automaticErrorRecovery()
//   Robot::loadModel(), Model::coriolis(const RobotState&), Model::zeroJacobian(Frame, state)
//   Torques(std::array<double, 7>), MotionFinished(Torques)
//   ControlException, NetworkException, Exception (what())
//
// The loop (runSelfClocked, on the caller's thread, until stopSelfClocked() or a lost
// connection). Each 1 ms state libfranka delivers is one cycle: the driver maps it into the
// ArmState that read() returns (fci_mapping.hpp), then calls sink.onCycle(time, dt), inside
// which the bench reads, steps its controller and writes. Between cycles it is in one of:
//
//   reading    Robot::read(). While inactive, in a reflex, in a user stop, and while active
//              until the first write(): the arm holds itself, state is readable. A write()
//              that is accepted here starts a motion (the read callback returns false).
//   moving     Robot::control(torque callback). The callback returns the torque the last
//              write() stored (gravity excluded; FCI adds it). A cycle without a write()
//              sends the previous torque again, which is what FCI itself does with a lost
//              packet; after kMaxCyclesWithoutCommand such cycles in a row the driver ends the
//              motion (MotionFinished), where FCI would have aborted it, and read() reports a
//              fault until the next write(). deactivate(), stopSelfClocked() and a command with
//              motion_finished end the motion the same way.
//   aborted    control() threw ControlException (a reflex, a discontinuity, a lost stream,
//              a user stop): the driver reads the state once (robot_mode, current_errors,
//              last_motion_errors say why) and goes back to reading. It never recovers on its
//              own: requestAutomaticErrorRecovery() asks for it; the loop then leaves read(),
//              calls Robot::automaticErrorRecovery() (a blocking TCP command; read() reports
//              kAutomaticErrorRecovery meanwhile) and reads again. The next write() restarts
//              control(), whose first command is checked against zero torque as a new motion.
//
// Collision thresholds and the load: setCollisionBehavior() and setLoad() are blocking
// commands that FCI refuses while a motion runs. With no loop running each is sent at once;
// otherwise it is queued and the loop thread sends it between two loops (at once when reading,
// at the end of the motion when moving).
//
// Threads: read(), write(), requestAutomaticErrorRecovery() and the lifecycle calls are meant
// for the loop thread (from inside sink.onCycle, as the bench does), or for any one thread
// while no loop runs. stopSelfClocked() may be called from any thread. The owner must join the
// loop thread before destroying the arm.
//
// Real-time: the two callbacks and read()/write() are noexcept (the callbacks are declared so:
// an escaping exception would terminate rather than unwind through libfranka) and allocate
// nothing; tests/fci_alloc_test.cpp counts.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

#include "controllers/types.hpp"
#include "drivers/arm.hpp"
#include "drivers/fci/fci_mapping.hpp"
#include "drivers/fci/fci_uri.hpp"
#include "drivers/monotonic_clock.hpp"

namespace hil::drivers::fci {

/// Cycles in a row without a write() after which the driver ends a motion (FCI aborts one
/// after 20 lost packets in a row: communication_constraints_violation).
inline constexpr int kMaxCyclesWithoutCommand = 20;
/// FCI's torque-rate limit, checked by backward Euler over 1 ms [Nm/s].
inline constexpr double kMaxTorqueRate = 1000.0;

struct FciArmConfig {
  std::string uri;  ///< fci://HOST[?...] (fci_uri.hpp)
  /// Sent with setCollisionBehavior at configure(); nullopt keeps what the robot has.
  std::optional<controllers::CollisionThresholds> thresholds;
};

/// Counters of the loop (read them from the loop thread, or after it has returned).
struct FciDiagnostics {
  std::uint64_t cycles{0};            ///< states delivered to the sink
  std::uint64_t control_loops{0};     ///< control() calls (motions started)
  std::uint64_t aborted_motions{0};   ///< ControlExceptions caught
  std::uint64_t recoveries{0};        ///< automaticErrorRecovery() calls that returned
  std::uint64_t commands_resent{0};   ///< moving cycles without a write() (torque resent)
  std::int64_t callback_ns_max{0};    ///< longest callback, sink included [ns, wall clock]
  std::int64_t callback_ns_total{0};  ///< sum over all callbacks [ns, wall clock]
};

template <typename Franka>
class FciArmT final : public Arm {
 public:
  using Robot = typename Franka::Robot;
  using RobotState = typename Franka::RobotState;
  using Torques = typename Franka::Torques;
  using Duration = typename Franka::Duration;
  using Model = typename Franka::Model;

  /// @throws ConfigurationError for a malformed URI (nothing is contacted before configure()).
  FciArmT(std::string name, FciArmConfig config)
      : Arm(std::move(name)), config_(std::move(config)) {
    const FciUriParse parsed = parseFciUri(config_.uri);
    if (!parsed.ok)
      throw ConfigurationError(this->name() + ": '" + config_.uri + "': " + parsed.error);
    endpoint_ = parsed.endpoint;
  }
  ~FciArmT() override { stop_.store(true); }

  [[nodiscard]] Clocking clocking() const noexcept override { return Clocking::kSelf; }
  [[nodiscard]] const FciEndpoint& endpoint() const noexcept { return endpoint_; }
  [[nodiscard]] const FciDiagnostics& diagnostics() const noexcept { return diag_; }
  /// what() of the last libfranka exception the loop caught ("" if none); static buffer.
  [[nodiscard]] const char* lastException() const noexcept { return last_exception_.data(); }

  /// The robot's own dynamic model (franka::Model, loaded at configure()) at the newest state:
  /// the Coriolis vector c = C(q, dq) dq [Nm] with the load the robot reports (I_total,
  /// m_total, F_x_Ctotal), and the end effector's zero Jacobian O_J_EE (O axes, reference point
  /// at EE; libfranka's column-major 6x7 unpacked). What it is for: checking the bench's URDF
  /// model (controllers::ArmModel, which the controllers use) against the robot's. Call it from
  /// the cycle (the loop thread, where the state is written). False before configure(), or if
  /// libfranka refuses.
  [[nodiscard]] bool robotModel(controllers::Vector7d& c,
                                controllers::Jacobian& O_J_EE) const noexcept {
    if (!model_) return false;
    try {
      // libfranka 0.9: the state's own overload, with the total load the robot reports.
      const std::array<double, 7> c_a = model_->coriolis(raw_state_);
      const std::array<double, 42> J_a =
          model_->zeroJacobian(Franka::Frame::kEndEffector, raw_state_);
      for (int j = 0; j < 7; ++j) {
        c[j] = c_a[static_cast<std::size_t>(j)];
        for (int i = 0; i < 6; ++i) O_J_EE(i, j) = J_a[static_cast<std::size_t>(6 * j + i)];
      }
      return true;
    } catch (...) {
      return false;
    }
  }

  [[nodiscard]] Status requestAutomaticErrorRecovery() noexcept override {
    if (!robot_) return Status::Refused(kRefusedUnconfigured);
    if (state_.robot_mode == controllers::RobotMode::kUserStopped) {
      return Status::Refused("release the user stop first");
    }
    if (state_.robot_mode == controllers::RobotMode::kReflex) {
      recovery_requested_.store(true);
      state_.robot_mode = controllers::RobotMode::kAutomaticErrorRecovery;
    }
    return Status::Ok();  // nothing to recover is not an error (as on the real arm)
  }

  /// Not real-time. @throws std::invalid_argument unless 0 <= lower <= upper, all finite;
  /// std::runtime_error if libfranka refuses (with no loop running).
  void setCollisionBehavior(const controllers::CollisionThresholds& t) override {
    checkCollisionThresholds(t);
    std::unique_lock lock(mutex_);
    if (!robot_) throw ConfigurationError(name() + ": setCollisionBehavior before configure()");
    if (loop_running_) {
      pending_thresholds_ = t;
      thresholds_pending_.store(true);
      return;
    }
    sendThresholds(t);
  }

  /// Not real-time. @throws std::invalid_argument (checkArmLoad); std::runtime_error if
  /// libfranka refuses (with no loop running).
  void setLoad(const ArmLoad& load) override {
    checkArmLoad(load);
    std::unique_lock lock(mutex_);
    if (!robot_) throw ConfigurationError(name() + ": setLoad before configure()");
    if (loop_running_) {
      pending_load_ = load;
      load_pending_.store(true);
      return;
    }
    sendLoad(load);
  }

  /// Runs the loop described at the top of the file. Not real-time itself; its callbacks are.
  void runSelfClocked(CycleSink& sink) override {
    {
      std::unique_lock lock(mutex_);
      if (!robot_) throw ConfigurationError(name() + ": runSelfClocked before configure()");
      loop_running_ = true;
    }
    stop_.store(false);
    sink_ = &sink;
    last_time_ = -1;
    while (!stop_.load()) {
      try {
        if (thresholds_pending_.exchange(false)) {
          controllers::CollisionThresholds t;
          {
            std::unique_lock lock(mutex_);
            t = pending_thresholds_;
          }
          sendThresholds(t);
        } else if (load_pending_.exchange(false)) {
          ArmLoad load;
          {
            std::unique_lock lock(mutex_);
            load = pending_load_;
          }
          sendLoad(load);
        } else if (recovery_requested_.load()) {
          recovery_requested_.store(false);
          robot_->automaticErrorRecovery();
          ++diag_.recoveries;
          publish(robot_->readOnce());
        } else if (wantMotion()) {
          startMotion();
        } else {
          robot_->read([this](const RobotState& s) noexcept { return readCycle(s); });
        }
      } catch (const typename Franka::ControlException& e) {
        moving_ = false;
        ++diag_.aborted_motions;
        remember(e.what());
        try {
          publish(robot_->readOnce());  // robot_mode and the errors that ended the motion
        } catch (const typename Franka::NetworkException& n) {
          lose(n.what());
        }
      } catch (const typename Franka::NetworkException& e) {
        lose(e.what());
      } catch (const typename Franka::Exception& e) {
        // A refused command (a recovery that needs manual action, thresholds out of range):
        // remembered, and the loop goes on reading.
        remember(e.what());
      } catch (const std::exception& e) {
        remember(e.what());
      }
    }
    sink_ = nullptr;
    std::unique_lock lock(mutex_);
    loop_running_ = false;
    if (finalized_) robot_.reset();
  }

  void stopSelfClocked() noexcept override { stop_.store(true); }

 protected:
  void onConfigure() override {
    const auto realtime = endpoint_.realtime_enforce ? Franka::RealtimeConfig::kEnforce
                                                     : Franka::RealtimeConfig::kIgnore;
    std::unique_ptr<Robot> robot;
    try {
      robot = std::make_unique<Robot>(endpoint_.host, realtime);
    } catch (const typename Franka::Exception& e) {
      throw ConfigurationError("cannot connect to the robot at " + endpoint_.host + " (" +
                               config_.uri + "): " + e.what());
    }
    std::unique_ptr<Model> model;
    try {
      model = std::make_unique<Model>(robot->loadModel());
    } catch (const typename Franka::Exception& e) {
      throw ConfigurationError("cannot load the robot's model from " + endpoint_.host + ": " +
                               e.what());
    }
    std::unique_lock lock(mutex_);
    robot_ = std::move(robot);
    model_ = std::move(model);
    disconnected_ = false;
    if (config_.thresholds) sendThresholds(*config_.thresholds);
    publish(robot_->readOnce());
  }

  void onActivate() override {
    // Re-synchronise: the held command is "no torque beyond gravity", and nothing starts
    // until the controller writes.
    command_ = {};
    start_requested_ = false;
    finish_requested_ = false;
    without_command_ = 0;
    controller_timeout_ = false;
  }

  void onDeactivate() noexcept override { start_requested_ = false; }

  void onShutdown() noexcept override {
    stop_.store(true);
    std::unique_lock lock(mutex_);
    finalized_ = true;
    if (!loop_running_) robot_.reset();
  }

  [[nodiscard]] Status doRead(TimeNs /*now*/, controllers::ArmState& state) override {
    state = state_;
    if (disconnected_) return Status::Disconnected("the connection to FCI was lost");
    if (controller_timeout_) {
      return Status::Fault("no command for 20 cycles: the driver ended the motion");
    }
    return Status::Ok();
  }

  [[nodiscard]] Status doWrite(TimeNs /*now*/, const controllers::ArmCommand& command) override {
    if (disconnected_) return Status::Disconnected("the connection to FCI was lost");
    switch (state_.robot_mode) {
      case controllers::RobotMode::kIdle:
      case controllers::RobotMode::kMove: break;
      case controllers::RobotMode::kReflex:
        return Status::Refused("arm is in a reflex; call requestAutomaticErrorRecovery()");
      case controllers::RobotMode::kAutomaticErrorRecovery:
        return Status::Refused("automatic error recovery is still running");
      case controllers::RobotMode::kUserStopped: return Status::Refused("user stop is engaged");
      default: return Status::Refused("the robot is not ready for torque control (mode)");
    }
    // FCI's one necessary condition on torque commands: the rate, against what the robot got
    // last cycle (zero for a motion that has yet to start). The command still goes out, so
    // the robot's own verdict is what read() reports next; the fault says it is coming.
    bool too_fast = false;
    if (!endpoint_.limit_rate) {
      for (std::size_t j = 0; j < 7; ++j) {
        const double previous = moving_ ? sent_[j] : 0.0;
        too_fast |= std::abs(command.tau_J[j] - previous) > kMaxTorqueRate * 1e-3 + 1e-9;
      }
    }
    command_ = command;
    written_ = true;
    controller_timeout_ = false;
    if (!moving_) start_requested_ = true;
    finish_requested_ = command.motion_finished;
    if (too_fast) {
      return Status::Fault(
          "torque rate above 1000 Nm/s: FCI aborts the motion "
          "(controller_torque_discontinuity)");
    }
    return Status::Ok();
  }

 private:
  void sendThresholds(const controllers::CollisionThresholds& t) {
    try {
      robot_->setCollisionBehavior(t.lower_torque, t.upper_torque, t.lower_force, t.upper_force);
    } catch (const typename Franka::Exception& e) {
      throw std::runtime_error(name() + ": setCollisionBehavior refused: " + e.what());
    }
  }

  void sendLoad(const ArmLoad& load) {
    try {
      robot_->setLoad(load.mass, load.F_x_Cload, load.I_load);
    } catch (const typename Franka::Exception& e) {
      throw std::runtime_error(name() + ": setLoad refused: " + e.what());
    }
  }

  [[nodiscard]] bool wantMotion() const noexcept {
    return active() && start_requested_ && !stop_.load() &&
           (state_.robot_mode == controllers::RobotMode::kIdle ||
            state_.robot_mode == controllers::RobotMode::kMove);
  }

  void startMotion() {
    start_requested_ = false;
    without_command_ = 0;
    sent_ = {};
    moving_ = true;
    ++diag_.control_loops;
    robot_->control(
        [this](const RobotState& s, Duration /*time_step*/) noexcept { return controlCycle(s); },
        endpoint_.limit_rate, endpoint_.cutoff_hz);
    moving_ = false;  // the motion finished (MotionFinished was returned)
  }

  void publish(const RobotState& s) noexcept {
    raw_state_ = s;  // for robotModel(): libfranka's model takes its own state type
    const controllers::RobotMode before = state_.robot_mode;
    toArmState(s, state_);
    // A recovery asked for but not yet begun: the loop leaves read() at the end of this cycle.
    if (recovery_requested_.load() && state_.robot_mode == controllers::RobotMode::kReflex &&
        before == controllers::RobotMode::kAutomaticErrorRecovery) {
      state_.robot_mode = controllers::RobotMode::kAutomaticErrorRecovery;
    }
  }

  /// One cycle for the sink; dt from the device's time stamps (0 on the loop's first cycle).
  void deliver() noexcept {
    const TimeNs now = state_.time;
    const TimeNs dt = last_time_ < 0 ? 0 : now - last_time_;
    last_time_ = now;
    ++diag_.cycles;
    sink_->onCycle(now, dt);
  }

  void account(TimeNs started) noexcept {
    const TimeNs took = monotonicNs() - started;
    diag_.callback_ns_max = std::max(diag_.callback_ns_max, took);
    diag_.callback_ns_total += took;
  }

  bool readCycle(const RobotState& s) noexcept {
    const TimeNs started = monotonicNs();
    publish(s);
    deliver();
    account(started);
    return !(stop_.load() || wantMotion() || recovery_requested_.load() ||
             thresholds_pending_.load() || load_pending_.load());
  }

  Torques controlCycle(const RobotState& s) noexcept {
    const TimeNs started = monotonicNs();
    publish(s);
    written_ = false;
    deliver();
    if (written_) {
      without_command_ = 0;
    } else {
      ++without_command_;
      ++diag_.commands_resent;
      if (without_command_ >= kMaxCyclesWithoutCommand) controller_timeout_ = true;
    }
    sent_ = command_.tau_J;
    Torques torques(command_.tau_J);
    const bool finish = stop_.load() || !active() || finish_requested_ || controller_timeout_;
    account(started);
    if (finish) {
      finish_requested_ = false;
      return Franka::motionFinished(torques);
    }
    return torques;
  }

  void remember(const char* what) noexcept {
    std::strncpy(last_exception_.data(), what, last_exception_.size() - 1);
    last_exception_.back() = '\0';
  }

  void lose(const char* what) noexcept {
    remember(what);
    disconnected_ = true;
    stop_.store(true);  // a lost connection needs configure() again: a new franka::Robot
  }

  FciArmConfig config_;
  FciEndpoint endpoint_;
  std::unique_ptr<Robot> robot_;
  std::unique_ptr<Model> model_;
  RobotState raw_state_{};

  // Shared with other threads.
  /// robot_'s lifetime, loop_running_, finalized_, pending_thresholds_, pending_load_
  std::mutex mutex_;
  bool loop_running_{false};
  bool finalized_{false};
  controllers::CollisionThresholds pending_thresholds_;
  std::atomic<bool> thresholds_pending_{false};
  ArmLoad pending_load_;
  std::atomic<bool> load_pending_{false};
  std::atomic<bool> stop_{false};
  std::atomic<bool> recovery_requested_{false};

  // The loop thread's (see "Threads" above).
  CycleSink* sink_{nullptr};
  controllers::ArmState state_;
  controllers::ArmCommand command_;
  std::array<double, 7> sent_{};  ///< the torque returned to libfranka last cycle [Nm]
  TimeNs last_time_{-1};
  bool moving_{false};
  bool written_{false};
  bool start_requested_{false};
  bool finish_requested_{false};
  bool controller_timeout_{false};
  bool disconnected_{false};
  int without_command_{0};
  FciDiagnostics diag_;
  std::array<char, 256> last_exception_{};
};

}  // namespace hil::drivers::fci
