// The libfranka stand-in's implementation (see franka/robot.h here for what it is, and
// sim_robot.hpp for how it behaves). Test support only.
#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <utility>

#include <franka/control_types.h>
#include <franka/exception.h>
#include <franka/lowpass_filter.h>
#include <franka/model.h>
#include <franka/robot.h>
#include <franka/robot_state.h>

#include "controllers/pose_math.hpp"
#include "drivers/fci/fci_mapping.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"
#include "tests/support/franka_shim/wire_robot.hpp"

namespace {

std::mutex& registryMutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, franka_shim::SimRobot*>& registry() {
  static std::map<std::string, franka_shim::SimRobot*> r;
  return r;
}

constexpr double kDeltaT = 1e-3;                  // [s]
constexpr double kMaxTorqueRate = 1000.0 - 1e-9;  // [Nm/s], libfranka's limiter value

}  // namespace

namespace franka_shim {

SimRobot::SimRobot(hil::sim::World& world, hil::sim::SimArm& arm) : world_(&world), arm_(arm) {
  arm_.configure();
  arm_.activate();
}

SimRobot::SimRobot(hil::devices::SimArmPort& port, hil::sim::SimArm& arm)
    : port_(&port), arm_(arm) {}

SimRobot::~SimRobot() { unregister(); }

void SimRobot::registerAt(const std::string& address) {
  std::lock_guard lock(registryMutex());
  address_ = address;
  registry()[address] = this;
}

void SimRobot::unregister() {
  std::lock_guard lock(registryMutex());
  if (!address_.empty()) registry().erase(address_);
  address_.clear();
}

}  // namespace franka_shim

namespace franka {

// ---- Errors --------------------------------------------------------------------------------

#define HIL_SHIM_BIND(name) \
  , name(errors_[static_cast<std::size_t>(hil::controllers::ArmError::name)])
Errors::Errors() : errors_ {}
HIL_FRANKA_ERROR_FLAGS(HIL_SHIM_BIND) {}
Errors::Errors(const Errors& other)
    : errors_(other.errors_) HIL_FRANKA_ERROR_FLAGS(HIL_SHIM_BIND) {}
Errors::Errors(const std::array<bool, 41>& errors)
    : errors_(errors) HIL_FRANKA_ERROR_FLAGS(HIL_SHIM_BIND) {}
#undef HIL_SHIM_BIND

Errors& Errors::operator=(Errors other) {
  errors_ = other.errors_;  // the references keep pointing into this->errors_
  return *this;
}

Errors::operator bool() const noexcept {
  for (bool e : errors_) {
    if (e) return true;
  }
  return false;
}

Errors::operator std::string() const {
  std::string s = "[";
  for (std::size_t i = 0; i < errors_.size(); ++i) {
    if (!errors_[i]) continue;
    if (s.size() > 1) s += ", ";
    s += std::string(hil::controllers::toString(static_cast<hil::controllers::ArmError>(i)));
  }
  return s + "]";
}

// ---- control types, filter, exceptions ------------------------------------------------------

Torques::Torques(const std::array<double, 7>& torques) noexcept : tau_J(torques) {}
Torques::Torques(std::initializer_list<double> torques) {
  if (torques.size() != tau_J.size())
    throw std::invalid_argument("Invalid number of elements in tau_J.");
  std::copy(torques.begin(), torques.end(), tau_J.begin());
}
Torques MotionFinished(const Torques& command) {
  Torques finished(command);
  finished.motion_finished = true;
  return finished;
}

double lowpassFilter(double sample_time, double y, double y_last, double cutoff_frequency) {
  const double gain =
      sample_time / (sample_time + 1.0 / (2.0 * std::numbers::pi * cutoff_frequency));
  return gain * y + (1.0 - gain) * y_last;
}

ControlException::ControlException(const std::string& what) noexcept : Exception(what) {}
IncompatibleVersionException::IncompatibleVersionException(uint16_t server,
                                                           uint16_t library) noexcept
    : Exception("libfranka: Incompatible library version (server version: " +
                std::to_string(server) + ", library version: " + std::to_string(library) + ")"),
      server_version(server),
      library_version(library) {}

// ---- Robot ----------------------------------------------------------------------------------

/// The in-process robot (sim_robot.hpp): a SimRobot registered at the address.
class SimLink {
 public:
  explicit SimLink(franka_shim::SimRobot& r) : robot(r) {}

  /// One 1 ms packet: lockstep, the world moves on, then the state it ends in; paced, the
  /// port's newest state at the stand-in's next deadline.
  RobotState nextState() {
    hil::devices::SimArmPort* port = robot.port();
    if (!port) {
      robot.world().step();
      return currentState();
    }
    // FCI's robot sends a state each 1 ms tick and applies the command that answers it at the
    // next: the stand-in waits for the world loop's next state (polling the port: it is the
    // network here), so each state is delivered once and each command meets its own tick.
    constexpr std::int64_t kPoll = 20'000, kTimeout = 100'000'000;  // [ns]
    const std::int64_t until = hil::drivers::monotonicNs() + kTimeout;
    while (port->ticks() == last_ticks_) {
      if (hil::drivers::monotonicNs() > until) {
        throw NetworkException("libfranka: UDP receive: Timeout");
      }
      hil::drivers::sleepNs(kPoll);
    }
    last_ticks_ = port->ticks();
    return currentState();
  }

  RobotState currentState() {
    hil::controllers::ArmState a;
    if (hil::devices::SimArmPort* port = robot.port()) {
      if (!port->latestState(a, state_tick_)) {
        throw NetworkException("libfranka: Connection timeout");
      }
    } else {
      (void)robot.arm().read(robot.world().time(), a);
    }
    return toRobotState(a);
  }

  /// The command to the arm; false if the arm refused it (lockstep: at once; paced: a refusal
  /// shows as the next state's mode, as on the wire).
  bool write(const hil::controllers::ArmCommand& command) {
    if (hil::devices::SimArmPort* port = robot.port()) {
      port->submit(command, state_tick_);
      return true;
    }
    return robot.arm().write(robot.world().time(), command).ok();
  }

  static RobotState toRobotState(const hil::controllers::ArmState& a) {
    RobotState s;
    s.q = a.q;
    s.dq = a.dq;
    s.tau_J = a.tau_J;
    s.dtau_J = a.dtau_J;
    s.tau_J_d = a.tau_J_d;
    s.tau_ext_hat_filtered = a.tau_ext_hat_filtered;
    s.O_T_EE = a.O_T_EE;
    s.O_F_ext_hat_K = a.O_F_ext_hat_K;
    s.K_F_ext_hat_K = a.K_F_ext_hat_K;
    for (std::size_t i = 0; i < 7; ++i) {
      s.joint_contact[i] = a.joint_contact[i] ? 1.0 : 0.0;
      s.joint_collision[i] = a.joint_collision[i] ? 1.0 : 0.0;
    }
    for (std::size_t i = 0; i < 6; ++i) {
      s.cartesian_contact[i] = a.cartesian_contact[i] ? 1.0 : 0.0;
      s.cartesian_collision[i] = a.cartesian_collision[i] ? 1.0 : 0.0;
    }
    s.O_ddP_O = {0.0, 0.0, -9.81};
    std::array<bool, 41> current{}, last{};
    for (std::size_t i = 0; i < 41; ++i) {
      current[i] = a.current_errors.test(static_cast<hil::controllers::ArmError>(i));
      last[i] = a.last_motion_errors.test(static_cast<hil::controllers::ArmError>(i));
    }
    s.current_errors = Errors(current);
    s.last_motion_errors = Errors(last);
    s.control_command_success_rate = a.control_command_success_rate;
    s.robot_mode = static_cast<RobotMode>(static_cast<int>(a.robot_mode));  // same order
    s.time = Duration(static_cast<uint64_t>(a.time / 1'000'000));
    return s;
  }

  [[noreturn]] void abort(const RobotState& s) {
    throw ControlException("libfranka: Move command aborted: motion aborted by reflex! " +
                           std::string(s.last_motion_errors) + " (robot mode " +
                           std::to_string(static_cast<int>(s.robot_mode)) + ")");
  }

  franka_shim::SimRobot& robot;

 private:
  std::uint64_t last_ticks_{0};  // paced: the port's tick count at the last state delivered
  std::uint64_t state_tick_{0};  // paced: the number of the state the next command answers
};

/// What a Robot is connected to, and what its Model loads from (libfranka's Network is the
/// TCP and UDP connection): in-process, a SimRobot; else the wire.
class Network {
 public:
  franka_shim::SimRobot* sim{nullptr};
  std::unique_ptr<franka_shim::WireRobot> wire;
};

class Robot::Impl {
 public:
  Network network;
  std::unique_ptr<SimLink> sim;  // in-process only
};

// In-process when a SimRobot is registered at the address (the tests that build their robot
// beside the driver), else FCI protocol 5 to address:1337 (wire_robot.hpp).
Robot::Robot(const std::string& franka_address, RealtimeConfig /*realtime_config*/,
             size_t /*log_size*/)
    : impl_(std::make_unique<Impl>()) {
  {
    std::lock_guard lock(registryMutex());
    const auto it = registry().find(franka_address);
    if (it != registry().end()) {
      impl_->network.sim = it->second;
      impl_->sim = std::make_unique<SimLink>(*it->second);
      return;
    }
  }
  impl_->network.wire = std::make_unique<franka_shim::WireRobot>(franka_address);
}

Robot::Robot(Robot&& other) noexcept = default;
Robot& Robot::operator=(Robot&& other) noexcept = default;
Robot::~Robot() noexcept = default;

RobotState Robot::readOnce() {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) return w->readOnce();
  if (impl_->sim->robot.loop_running)
    throw InvalidOperationException("libfranka: a loop is running");
  return impl_->sim->nextState();
}

void Robot::read(std::function<bool(const RobotState&)> read_callback) {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) return w->read(read_callback);
  SimLink& r = *impl_->sim;
  if (r.robot.loop_running) throw InvalidOperationException("libfranka: a loop is running");
  r.robot.loop_running = true;
  struct Guard {
    bool& flag;
    ~Guard() { flag = false; }
  } guard{r.robot.loop_running};
  while (read_callback(r.nextState())) {}
}

void Robot::control(std::function<Torques(const RobotState&, franka::Duration)> control_callback,
                    bool limit_rate, double cutoff_frequency) {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) {
    return w->control(control_callback, limit_rate, cutoff_frequency);
  }
  SimLink& r = *impl_->sim;
  if (r.robot.loop_running) throw InvalidOperationException("libfranka: a loop is running");
  r.robot.loop_running = true;
  struct Guard {
    bool& flag;
    ~Guard() { flag = false; }
  } guard{r.robot.loop_running};
  // The Move command: the motion starts at zero torque; one cycle passes until it runs.
  if (r.robot.port() && r.currentState().robot_mode != RobotMode::kIdle) {
    throw ControlException(
        "libfranka: Move command rejected: command not possible in the "
        "current mode");
  }
  if (!r.write(hil::controllers::ArmCommand{})) {
    throw ControlException(
        "libfranka: Move command rejected: command not possible in the "
        "current mode");
  }
  RobotState state = r.nextState();
  // Paced, the Move takes effect with the world's next step: wait a few packets for it.
  for (int i = 0; r.robot.port() && i < 10 && state.robot_mode == RobotMode::kIdle; ++i) {
    (void)r.write(hil::controllers::ArmCommand{});
    state = r.nextState();
  }
  if (state.robot_mode != RobotMode::kMove) r.abort(state);  // a reflex as it started
  Duration previous = state.time;
  bool first = true;
  for (;;) {
    Torques torques = control_callback(state, first ? Duration(0) : state.time - previous);
    first = false;
    previous = state.time;
    for (std::size_t i = 0; i < 7; ++i) {
      double& tau = torques.tau_J[i];
      if (cutoff_frequency < kMaxCutoffFrequency) {
        tau = lowpassFilter(kDeltaT, tau, state.tau_J_d[i], cutoff_frequency);
      }
      if (limit_rate) {
        const double step = kMaxTorqueRate * kDeltaT;
        tau = std::clamp(tau, state.tau_J_d[i] - step, state.tau_J_d[i] + step);
      }
      if (!std::isfinite(tau)) throw std::invalid_argument("Commanding value is infinite or NaN.");
    }
    if (r.robot.losing() == 0) {
      hil::controllers::ArmCommand command;
      command.tau_J = torques.tau_J;
      command.motion_finished = torques.motion_finished;
      (void)r.write(command);  // a refusal shows as the next state's mode
    }
    state = r.nextState();
    if (torques.motion_finished && state.robot_mode != RobotMode::kReflex) return;
    if (state.robot_mode != RobotMode::kMove) r.abort(state);
  }
}

void Robot::setCollisionBehavior(const std::array<double, 7>& lower_torque_thresholds,
                                 const std::array<double, 7>& upper_torque_thresholds,
                                 const std::array<double, 6>& lower_force_thresholds,
                                 const std::array<double, 6>& upper_force_thresholds) {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) {
    return w->setCollisionBehavior(lower_torque_thresholds, upper_torque_thresholds,
                                   lower_force_thresholds, upper_force_thresholds);
  }
  SimLink& r = *impl_->sim;
  if (r.robot.loop_running) {
    throw CommandException(
        "libfranka: Set Collision Behavior command rejected: command not "
        "possible in the current mode");
  }
  hil::controllers::CollisionThresholds t;
  t.lower_torque = lower_torque_thresholds;
  t.upper_torque = upper_torque_thresholds;
  t.lower_force = lower_force_thresholds;
  t.upper_force = upper_force_thresholds;
  if (hil::devices::SimArmPort* port = r.robot.port()) {
    if (!port->setCollisionBehavior(t, 1'000'000'000)) {
      throw CommandException("libfranka: Set Collision Behavior command rejected");
    }
    return;
  }
  try {
    r.robot.arm().setCollisionBehavior(t);
  } catch (const std::invalid_argument& e) {
    throw CommandException(std::string("libfranka: Set Collision Behavior command rejected: ") +
                           e.what());
  }
}

void Robot::setLoad(double load_mass, const std::array<double, 3>& F_x_Cload,
                    const std::array<double, 9>& load_inertia) {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) {
    return w->setLoad(load_mass, F_x_Cload, load_inertia);
  }
  if (impl_->sim->robot.loop_running) {
    throw CommandException(
        "libfranka: Set Load command rejected: command not possible in the current mode");
  }
  if (hil::devices::SimArmPort* port = impl_->sim->robot.port()) {
    // Paced: a TCP command the world loop applies between two steps (the arm is its thread's).
    if (!port->setLoad({load_mass, F_x_Cload, load_inertia}, 1'000'000'000)) {
      throw CommandException("libfranka: Set Load command rejected");
    }
    return;
  }
  try {
    impl_->sim->robot.arm().setLoad({load_mass, F_x_Cload, load_inertia});
  } catch (const std::invalid_argument& e) {
    throw CommandException(std::string("libfranka: Set Load command rejected: ") + e.what());
  }
}

void Robot::automaticErrorRecovery() {
  if (franka_shim::WireRobot* w = impl_->network.wire.get()) return w->automaticErrorRecovery();
  SimLink& r = *impl_->sim;
  if (r.robot.loop_running) throw InvalidOperationException("libfranka: a loop is running");
  if (hil::devices::SimArmPort* port = r.robot.port()) {
    // Sent over TCP; the world loop passes it on and the robot answers when it is idle again
    // (the SimArm waits for the arm to be at rest: at most 10 s here, wall clock).
    port->requestRecovery();
    const std::int64_t until = hil::drivers::monotonicNs() + 10'000'000'000;
    hil::drivers::sleepNs(5'000'000);
    while (r.currentState().robot_mode == RobotMode::kAutomaticErrorRecovery ||
           r.currentState().robot_mode == RobotMode::kReflex) {
      if (hil::drivers::monotonicNs() > until) {
        throw CommandException("libfranka: Automatic Error Recovery command aborted");
      }
      hil::drivers::sleepNs(1'000'000);
    }
    if (r.currentState().robot_mode != RobotMode::kIdle) {
      throw CommandException("libfranka: Automatic Error Recovery command aborted");
    }
    return;
  }
  if (!r.robot.arm().requestAutomaticErrorRecovery().ok()) {
    throw CommandException("libfranka: Automatic Error Recovery command rejected");
  }
  // The command returns when the robot has recovered (at most 10 s of simulated time here).
  for (int i = 0; i < 10'000; ++i) {
    if (r.currentState().robot_mode != RobotMode::kAutomaticErrorRecovery) break;
    r.robot.world().step();
  }
  if (r.currentState().robot_mode != RobotMode::kIdle) {
    throw CommandException("libfranka: Automatic Error Recovery command aborted");
  }
}

// ---- Model ----------------------------------------------------------------------------------

Model Robot::loadModel() { return Model(impl_->network); }

}  // namespace franka

namespace franka {

/// What a Model evaluates: the served library (over the wire) or the simulated arm's model.
class ModelLibrary {
 public:
  virtual ~ModelLibrary() = default;
  virtual std::array<double, 42> zeroJacobian(Frame frame, const RobotState& state) = 0;
  virtual std::array<double, 7> coriolis(const std::array<double, 7>& q,
                                         const std::array<double, 7>& dq,
                                         const std::array<double, 9>& I_total, double m_total,
                                         const std::array<double, 3>& F_x_Ctotal) noexcept = 0;
};

namespace {

/// The served model library, called as libfranka's Model calls it.
class WireLibrary final : public ModelLibrary {
 public:
  explicit WireLibrary(const std::vector<std::uint8_t>& bytes) : lib_(bytes) {}

  std::array<double, 42> zeroJacobian(Frame frame, const RobotState& state) override {
    std::array<double, 42> J{};
    const auto k = static_cast<std::size_t>(frame);
    if (frame == Frame::kJoint1) {
      lib_.O_J_J1(J.data());
    } else if (frame == Frame::kEndEffector) {
      lib_.O_J_J9(state.q.data(), state.F_T_EE.data(), J.data());
    } else {
      lib_.O_J_J2_8[k - 1](state.q.data(), J.data());
    }
    return J;
  }

  std::array<double, 7> coriolis(const std::array<double, 7>& q, const std::array<double, 7>& dq,
                                 const std::array<double, 9>& I_total, double m_total,
                                 const std::array<double, 3>& F_x_Ctotal) noexcept override {
    std::array<double, 7> c{};
    lib_.c_NE(q.data(), dq.data(), I_total.data(), m_total, F_x_Ctotal.data(), c.data());
    return c;
  }

 private:
  franka_shim::WireModelLibrary lib_;
};

/// The in-process robot's model: the simulated arm's own (its load folded in).
class SimLibrary final : public ModelLibrary {
 public:
  explicit SimLibrary(franka_shim::SimRobot& robot)
      : model_(robot.arm().model()), data_(model_->makeData()) {}

  std::array<double, 42> zeroJacobian(Frame frame, const RobotState& robot_state) override {
    if (frame != Frame::kFlange && frame != Frame::kEndEffector) {
      throw ModelException("libfranka stand-in: only kFlange and kEndEffector are modelled");
    }
    const hil::controllers::ArmModel& m = *model_;
    hil::controllers::ArmData& d = data_;
    const hil::controllers::Vector7d q = hil::controllers::toVector(robot_state.q);
    hil::controllers::Jacobian O_J_F;
    m.zeroJacobian(d, q, m.tipFrame(), O_J_F);
    if (frame == Frame::kEndEffector) {
      // EE is F_T_EE beyond the flange (as FCI's): its point moves with v_F + w x r, r from the
      // flange's origin to EE's (the state's O_T_EE), both in O.
      const Eigen::Vector3d r =
          Eigen::Vector3d(robot_state.O_T_EE[12], robot_state.O_T_EE[13], robot_state.O_T_EE[14]) -
          m.pose(d, q, m.tipFrame()).translation();
      for (int j = 0; j < 7; ++j) {
        const Eigen::Vector3d w_j = O_J_F.block<3, 1>(3, j);
        O_J_F.block<3, 1>(0, j) += w_j.cross(r);
      }
    }
    std::array<double, 42> out{};
    for (int j = 0; j < 7; ++j) {
      for (int i = 0; i < 6; ++i) out[static_cast<std::size_t>(6 * j + i)] = O_J_F(i, j);
    }
    return out;
  }

  std::array<double, 7> coriolis(const std::array<double, 7>& q, const std::array<double, 7>& dq,
                                 const std::array<double, 9>& /*I_total*/, double /*m_total*/,
                                 const std::array<double, 3>& /*F_x_Ctotal*/) noexcept override {
    hil::controllers::Vector7d c;
    model_->coriolis(data_, hil::controllers::toVector(q), hil::controllers::toVector(dq), c);
    std::array<double, 7> out{};
    for (std::size_t j = 0; j < 7; ++j) out[j] = c[static_cast<Eigen::Index>(j)];
    return out;
  }

 private:
  std::shared_ptr<const hil::controllers::ArmModel> model_;
  hil::controllers::ArmData data_;
};

std::unique_ptr<ModelLibrary> loadLibrary(Network& network) {
  if (network.wire) return std::make_unique<WireLibrary>(network.wire->loadModelLibrary());
  return std::make_unique<SimLibrary>(*network.sim);  // the SimRobot configured its arm
}

}  // namespace

Model::Model(Network& network) : library_(loadLibrary(network)) {}
Model::Model(Model&& model) noexcept = default;
Model& Model::operator=(Model&& model) noexcept = default;
Model::~Model() noexcept = default;

std::array<double, 42> Model::zeroJacobian(Frame frame, const RobotState& robot_state) const {
  return library_->zeroJacobian(frame, robot_state);
}

std::array<double, 7> Model::coriolis(const RobotState& robot_state) const noexcept {
  return coriolis(robot_state.q, robot_state.dq, robot_state.I_total, robot_state.m_total,
                  robot_state.F_x_Ctotal);
}

std::array<double, 7> Model::coriolis(const std::array<double, 7>& q,
                                      const std::array<double, 7>& dq,
                                      const std::array<double, 9>& I_total, double m_total,
                                      const std::array<double, 3>& F_x_Ctotal) const noexcept {
  return library_->coriolis(q, dq, I_total, m_total, F_x_Ctotal);
}

}  // namespace franka
