// The libfranka stand-in over FCI protocol 5 (wire_robot.hpp says what and how). Test support.
#include <dlfcn.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

#include <franka/exception.h>
#include <franka/lowpass_filter.h>

#include "controllers/device_types.hpp"
#include "drivers/monotonic_clock.hpp"
#include "tests/support/franka_shim/wire_robot.hpp"

namespace franka_shim {

namespace {

using hil::test::getAt;
using hil::test::putAt;
using hil::test::Response;

// Commands (the protocol page's enum).
constexpr std::uint32_t kMove = 1, kStopMove = 2, kSetCollisionBehavior = 4, kSetLoad = 10,
                        kAutomaticErrorRecovery = 12, kLoadModelLibrary = 13;
// Move request enums, and the state's enums they show as.
constexpr std::uint32_t kExternalController = 2, kJointVelocityGenerator = 1;
constexpr std::uint8_t kStateJointVelocity = 2, kStateExternalController = 2;
constexpr std::uint8_t kRobotModeMove = 2;
// Move statuses.
constexpr std::uint8_t kMotionStarted = 1, kReflexAborted = 6, kEmergencyAborted = 7,
                       kInputErrorAborted = 8;

constexpr int kStateTimeoutMs = 1000;             // no state for this long: the connection is lost
constexpr double kDeltaT = 1e-3;                  // [s]
constexpr double kMaxTorqueRate = 1000.0 - 1e-9;  // [Nm/s], libfranka's limiter value

// The state's 41 flags are in libfranka-common's research_interface::robot::Error order, which
// is not the order of franka::Errors' members (the stand-in's Errors(array) binds by member
// position, controllers::ArmError): entry i is the member the wire's flag i is.
constexpr std::array<hil::controllers::ArmError, 41> kWireFlag{
    hil::controllers::ArmError::joint_position_limits_violation,
    hil::controllers::ArmError::cartesian_position_limits_violation,
    hil::controllers::ArmError::self_collision_avoidance_violation,
    hil::controllers::ArmError::joint_velocity_violation,
    hil::controllers::ArmError::cartesian_velocity_violation,
    hil::controllers::ArmError::force_control_safety_violation,
    hil::controllers::ArmError::joint_reflex,
    hil::controllers::ArmError::cartesian_reflex,
    hil::controllers::ArmError::max_goal_pose_deviation_violation,
    hil::controllers::ArmError::max_path_pose_deviation_violation,
    hil::controllers::ArmError::cartesian_velocity_profile_safety_violation,
    hil::controllers::ArmError::joint_position_motion_generator_start_pose_invalid,
    hil::controllers::ArmError::joint_motion_generator_position_limits_violation,
    hil::controllers::ArmError::joint_motion_generator_velocity_limits_violation,
    hil::controllers::ArmError::joint_motion_generator_velocity_discontinuity,
    hil::controllers::ArmError::joint_motion_generator_acceleration_discontinuity,
    hil::controllers::ArmError::cartesian_position_motion_generator_start_pose_invalid,
    hil::controllers::ArmError::cartesian_motion_generator_elbow_limit_violation,
    hil::controllers::ArmError::cartesian_motion_generator_velocity_limits_violation,
    hil::controllers::ArmError::cartesian_motion_generator_velocity_discontinuity,
    hil::controllers::ArmError::cartesian_motion_generator_acceleration_discontinuity,
    hil::controllers::ArmError::cartesian_motion_generator_elbow_sign_inconsistent,
    hil::controllers::ArmError::cartesian_motion_generator_start_elbow_invalid,
    hil::controllers::ArmError::force_controller_desired_force_tolerance_violation,
    hil::controllers::ArmError::start_elbow_sign_inconsistent,
    hil::controllers::ArmError::communication_constraints_violation,
    hil::controllers::ArmError::power_limit_violation,
    hil::controllers::ArmError::cartesian_motion_generator_joint_position_limits_violation,
    hil::controllers::ArmError::cartesian_motion_generator_joint_velocity_limits_violation,
    hil::controllers::ArmError::cartesian_motion_generator_joint_velocity_discontinuity,
    hil::controllers::ArmError::cartesian_motion_generator_joint_acceleration_discontinuity,
    hil::controllers::ArmError::cartesian_position_motion_generator_invalid_frame,
    hil::controllers::ArmError::controller_torque_discontinuity,
    hil::controllers::ArmError::joint_p2p_insufficient_torque_for_planning,
    hil::controllers::ArmError::tau_j_range_violation,
    hil::controllers::ArmError::instability_detected,
    hil::controllers::ArmError::joint_move_in_wrong_direction,
    hil::controllers::ArmError::cartesian_spline_motion_generator_violation,
    hil::controllers::ArmError::joint_via_motion_generator_planning_joint_limit_violation,
    hil::controllers::ArmError::base_acceleration_initialization_timeout,
    hil::controllers::ArmError::base_acceleration_invalid_reading,
};

std::vector<std::uint8_t> doubles(std::initializer_list<const double*> arrays,
                                  std::initializer_list<std::size_t> sizes) {
  std::vector<std::uint8_t> out;
  auto size = sizes.begin();
  for (const double* a : arrays) {
    const std::size_t n = *size++;
    const std::size_t at = out.size();
    out.resize(at + 8 * n);
    for (std::size_t i = 0; i < n; ++i) putAt(out.data(), at + 8 * i, a[i]);
  }
  return out;
}

const char* moveStatusText(std::uint8_t status) {
  switch (status) {
    case 0: return "success";
    case 1: return "motion started";
    case 2: return "preempted";
    case 3: return "command not possible in the current mode";
    case 4: return "start at singular pose rejected";
    case 5: return "invalid argument";
    case 6: return "motion aborted by reflex!";
    case 7: return "User Stop pressed!";
    case 8: return "motion aborted by input error!";
    case 9: return "aborted";
    default: return "unexpected status";
  }
}

const char* setterStatusText(std::uint8_t status) {
  switch (status) {
    case 1: return "command not possible in the current mode";
    case 2: return "invalid argument";
    default: return "unexpected status";
  }
}

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

/// The state's fields in libfranka's RobotState, and the totals libfranka derives from them.
franka::RobotState toRobotState(const hil::test::State& w) {
  franka::RobotState s;
  auto copy = [&w](auto& out, std::size_t offset) {
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = w.at(offset, i);
  };
  copy(s.O_T_EE, 8);
  copy(s.F_T_EE, 264);
  copy(s.EE_T_K, 392);
  s.m_ee = w.at(776, 0);
  copy(s.I_ee, 784);
  copy(s.F_x_Cee, 856);
  s.m_load = w.at(880, 0);
  copy(s.I_load, 888);
  copy(s.F_x_Cload, 960);
  copy(s.tau_J, 1016);
  copy(s.tau_J_d, 1072);
  copy(s.dtau_J, 1128);
  copy(s.q, 1184);
  copy(s.dq, 1296);
  copy(s.joint_contact, 1464);
  copy(s.cartesian_contact, 1520);
  copy(s.joint_collision, 1568);
  copy(s.cartesian_collision, 1624);
  copy(s.tau_ext_hat_filtered, 1672);
  copy(s.O_F_ext_hat_K, 1728);
  copy(s.K_F_ext_hat_K, 1776);
  copy(s.O_ddP_O, 1872);
  std::array<bool, 41> errors{}, reflex{};
  for (std::size_t i = 0; i < 41; ++i) {
    const auto member = static_cast<std::size_t>(kWireFlag[i]);
    errors[member] = w.error(i);
    reflex[member] = w.reflex_reason(i);
  }
  s.current_errors = franka::Errors(errors);
  s.last_motion_errors = franka::Errors(reflex);
  s.control_command_success_rate = w.control_command_success_rate();
  s.robot_mode = static_cast<franka::RobotMode>(w.robot_mode());  // the same order
  s.time = franka::Duration(w.message_id());
  // The total load beyond the flange: mass, centre of mass (mass-weighted), and the inertia
  // about the total's centre of mass (each part's inertia moved to the flange by the
  // parallel-axis theorem, I_F = I_C - m [c]x [c]x, summed, then moved to the total's centre).
  s.m_total = s.m_ee + s.m_load;
  const Eigen::Vector3d c_ee(s.F_x_Cee.data()), c_load(s.F_x_Cload.data());
  const Eigen::Vector3d c_total = s.m_total > 0.0
                                      ? ((s.m_ee * c_ee + s.m_load * c_load) / s.m_total).eval()
                                      : Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) s.F_x_Ctotal[static_cast<std::size_t>(i)] = c_total[i];
  const Eigen::Matrix3d I_ee = Eigen::Map<const Eigen::Matrix3d>(s.I_ee.data());
  const Eigen::Matrix3d I_load = Eigen::Map<const Eigen::Matrix3d>(s.I_load.data());
  Eigen::Matrix3d I_F = Eigen::Matrix3d::Zero();
  if (s.m_ee > 0.0) I_F += I_ee - s.m_ee * skew(c_ee) * skew(c_ee);
  if (s.m_load > 0.0) I_F += I_load - s.m_load * skew(c_load) * skew(c_load);
  const Eigen::Matrix3d I_total = I_F + s.m_total * skew(c_total) * skew(c_total);
  Eigen::Map<Eigen::Matrix3d>(s.I_total.data()) = I_total;
  return s;
}

}  // namespace

WireRobot::WireRobot(const std::string& address) : client_(address, kFciCommandPort) {
  if (!client_.tcpConnected()) {
    throw franka::NetworkException("libfranka: Connection to " + address + ":1337 refused");
  }
  const std::optional<Response> r = client_.connect(5);
  if (!r || r->payload.size() < 3) {
    throw franka::NetworkException("libfranka: Connect: no response from " + address);
  }
  if (r->status() != 0) {
    throw franka::IncompatibleVersionException(getAt<std::uint16_t>(r->payload.data(), 1), 5);
  }
}

franka::RobotState WireRobot::update() {
  // Whatever is queued: the newest above the last delivered; if none, wait for one.
  hil::test::State s;
  bool got = false;
  const std::int64_t until = hil::drivers::monotonicNs() + kStateTimeoutMs * 1'000'000LL;
  for (;;) {
    int wait_ms = 0;
    if (!got) {
      wait_ms = static_cast<int>(
          std::max<std::int64_t>(0, (until - hil::drivers::monotonicNs()) / 1'000'000));
    }
    pollfd p{client_.udpFd(), POLLIN, 0};
    if (::poll(&p, 1, wait_ms) <= 0) {
      if (got) break;
      if (hil::drivers::monotonicNs() >= until) {
        throw franka::NetworkException("libfranka: UDP receive: Timeout");
      }
      continue;
    }
    if (!client_.receiveState(s, 0)) continue;  // wrong size: libfranka drops it too
    // As libfranka's receiveRobotState: only a message_id above the last one taken (which
    // starts at 0) is a new state.
    if (s.message_id() > last_id_) {
      raw_ = s;
      last_id_ = s.message_id();
      have_state_ = true;
      got = true;
    }
  }
  return toRobotState(raw_);
}

franka::RobotState WireRobot::readOnce() {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  return update();
}

void WireRobot::read(const std::function<bool(const franka::RobotState&)>& read_callback) {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  loop_running_ = true;
  struct Guard {
    bool& flag;
    ~Guard() { flag = false; }
  } guard{loop_running_};
  while (read_callback(update())) {}
}

std::optional<Response> WireRobot::poll(std::uint32_t command_id) {
  for (;;) {
    pollfd p{client_.tcpFd(), POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0) break;
    std::optional<Response> r = client_.receive(1000);
    if (!r) throw franka::NetworkException("libfranka: TCP connection closed");
    responses_.push_back(std::move(*r));
  }
  for (auto it = responses_.begin(); it != responses_.end(); ++it) {
    if (it->command_id == command_id) {
      Response r = std::move(*it);
      responses_.erase(it);
      return r;
    }
  }
  return std::nullopt;
}

std::optional<Response> WireRobot::await(std::uint32_t command_id, int timeout_ms) {
  const std::int64_t until = hil::drivers::monotonicNs() + timeout_ms * 1'000'000LL;
  for (;;) {
    if (std::optional<Response> r = poll(command_id)) return r;
    const std::int64_t left = until - hil::drivers::monotonicNs();
    if (left <= 0) return std::nullopt;
    pollfd p{client_.tcpFd(), POLLIN, 0};
    (void)::poll(&p, 1, static_cast<int>(left / 1'000'000) + 1);
  }
}

Response WireRobot::execute(std::uint32_t command, const std::vector<std::uint8_t>& payload,
                            int timeout_ms) {
  const std::uint32_t id = client_.request(command, payload);
  std::optional<Response> r = await(id, timeout_ms);
  if (!r) throw franka::NetworkException("libfranka: TCP receive: Timeout");
  return std::move(*r);
}

void WireRobot::sendCommand(const std::array<double, 7>& tau_J_d, bool finished) {
  hil::test::CommandOut c;
  c.message_id(last_id_);
  c.dq_c({});  // the joint velocity generator of torque control: at rest
  c.tau_J_d(tau_J_d);
  c.finished(finished);
  client_.send(c);
}

bool WireRobot::inMotionModes() const noexcept {
  return raw_.robot_mode() == kRobotModeMove &&
         raw_.motion_generator_mode() == kStateJointVelocity &&
         raw_.controller_mode() == kStateExternalController;
}

void WireRobot::throwMotionEnd(std::uint32_t move_id) {
  // libfranka's throwOnMotionError: the motion ended without being finished; the Move
  // response says why, the state's last_motion_errors which flags.
  const std::optional<Response> r = await(move_id, 1000);
  const std::string errors = std::string(toRobotState(raw_).last_motion_errors);
  if (!r) throw franka::NetworkException("libfranka: Move response: Timeout");
  const std::uint8_t status = r->status();
  std::string what = "libfranka: Move command aborted: " + std::string(moveStatusText(status));
  if (status == kReflexAborted || status == kInputErrorAborted || status == kEmergencyAborted) {
    what += " " + errors;
  }
  char rate[64];
  std::snprintf(rate, sizeof rate, " control_command_success_rate: %.2f",
                raw_.control_command_success_rate());
  throw franka::ControlException(what + rate);
}

void WireRobot::cancelMotion(std::uint32_t move_id) {
  const std::uint32_t stop_id = client_.request(kStopMove, {});
  (void)await(stop_id, 1000);
  (void)await(move_id, 1000);
}

void WireRobot::control(
    const std::function<franka::Torques(const franka::RobotState&, franka::Duration)>& callback,
    bool limit_rate, double cutoff_frequency) {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  loop_running_ = true;
  struct Guard {
    bool& flag;
    ~Guard() { flag = false; }
  } guard{loop_running_};

  // Move: external controller, joint velocity generator, libfranka's default deviations.
  std::vector<std::uint8_t> move(56);
  putAt(move.data(), 0, kExternalController);
  putAt(move.data(), 4, kJointVelocityGenerator);
  const std::array<double, 6> deviation{10.0, 3.12, 2.0 * std::numbers::pi,
                                        10.0, 3.12, 2.0 * std::numbers::pi};
  for (std::size_t i = 0; i < 6; ++i) putAt(move.data(), 8 + 8 * i, deviation[i]);
  const std::uint32_t move_id = client_.request(kMove, move);
  const std::optional<Response> started = await(move_id, 2000);
  if (!started) throw franka::NetworkException("libfranka: Move response: Timeout");
  if (started->status() != kMotionStarted) {
    throw franka::CommandException(std::string("libfranka: Move command rejected: ") +
                                   moveStatusText(started->status()));
  }
  // States until they show the motion's modes (or the Move response says it ended).
  franka::RobotState state = update();
  for (int i = 0; !inMotionModes(); ++i) {
    if (raw_.robot_mode() != kRobotModeMove && i > 2) throwMotionEnd(move_id);
    if (std::optional<Response> r = poll(move_id)) {
      responses_.push_back(std::move(*r));
      throwMotionEnd(move_id);
    }
    if (i > 100) throw franka::ControlException("libfranka: the motion did not start");
    state = update();
  }

  franka::Duration previous = state.time;
  bool first = true;
  try {
    for (;;) {
      franka::Torques torques =
          callback(state, first ? franka::Duration(0) : state.time - previous);
      first = false;
      previous = state.time;
      for (std::size_t i = 0; i < 7; ++i) {
        double& tau = torques.tau_J[i];
        if (cutoff_frequency < franka::kMaxCutoffFrequency) {
          tau = franka::lowpassFilter(kDeltaT, tau, state.tau_J_d[i], cutoff_frequency);
        }
        if (limit_rate) {
          const double step = kMaxTorqueRate * kDeltaT;
          tau = std::clamp(tau, state.tau_J_d[i] - step, state.tau_J_d[i] + step);
        }
        if (!std::isfinite(tau)) {
          throw std::invalid_argument("Commanding value is infinite or NaN.");
        }
      }
      if (torques.motion_finished) {
        // finishMotion: the finished command answers each state until the Move response.
        for (int i = 0; i < 1000; ++i) {
          sendCommand(torques.tau_J, true);
          if (std::optional<Response> r = poll(move_id)) {
            if (r->status() == 0) return;
            responses_.push_back(std::move(*r));
            throwMotionEnd(move_id);
          }
          state = update();
        }
        throw franka::ControlException("libfranka: the motion did not finish");
      }
      sendCommand(torques.tau_J, false);
      state = update();
      if (!inMotionModes()) throwMotionEnd(move_id);
    }
  } catch (const franka::ControlException&) {
    throw;
  } catch (const franka::NetworkException&) {
    throw;
  } catch (...) {
    try {
      cancelMotion(move_id);
    } catch (...) {}
    throw;
  }
}

void WireRobot::setCollisionBehavior(const std::array<double, 7>& lower_torque,
                                     const std::array<double, 7>& upper_torque,
                                     const std::array<double, 6>& lower_force,
                                     const std::array<double, 6>& upper_force) {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  const std::vector<std::uint8_t> payload =
      doubles({lower_torque.data(), upper_torque.data(), lower_torque.data(), upper_torque.data(),
               lower_force.data(), upper_force.data(), lower_force.data(), upper_force.data()},
              {7, 7, 7, 7, 6, 6, 6, 6});
  const Response r = execute(kSetCollisionBehavior, payload);
  if (r.status() != 0) {
    throw franka::CommandException(
        std::string("libfranka: Set Collision Behavior command rejected: ") +
        setterStatusText(r.status()));
  }
}

void WireRobot::setLoad(double m_load, const std::array<double, 3>& F_x_Cload,
                        const std::array<double, 9>& I_load) {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  const std::vector<std::uint8_t> payload =
      doubles({&m_load, F_x_Cload.data(), I_load.data()}, {1, 3, 9});
  const Response r = execute(kSetLoad, payload);
  if (r.status() != 0) {
    throw franka::CommandException(std::string("libfranka: Set Load command rejected: ") +
                                   setterStatusText(r.status()));
  }
}

void WireRobot::automaticErrorRecovery() {
  if (loop_running_) throw franka::InvalidOperationException("libfranka: a loop is running");
  // The robot answers when it is idle again (the simulated arm waits for it to be at rest).
  const Response r = execute(kAutomaticErrorRecovery, {}, 15'000);
  if (r.status() != 0) {
    static constexpr const char* kWhy[] = {"",
                                           "command not possible in the current mode",
                                           "manual error recovery required",
                                           "motion aborted by reflex!",
                                           "User Stop pressed!",
                                           "aborted"};
    throw franka::CommandException(
        std::string("libfranka: Automatic Error Recovery command aborted: ") +
        (r.status() < 6 ? kWhy[r.status()] : "unexpected status"));
  }
}

std::vector<std::uint8_t> WireRobot::loadModelLibrary() {
  const Response r = execute(kLoadModelLibrary, {0 /* x64 */, 0 /* Linux */}, 10'000);
  if (r.status() != 0 || r.payload.size() < 2) {
    throw franka::ModelException("libfranka: Load Model Library command failed");
  }
  return {r.payload.begin() + 1, r.payload.end()};
}

// ---- the model library --------------------------------------------------------------------

WireModelLibrary::WireModelLibrary(const std::vector<std::uint8_t>& bytes) {
  // As libfranka's LibraryDownloader: a temporary file, loaded, then no longer needed.
  std::string path = (std::filesystem::temp_directory_path() / "hil-franka-model-XXXXXX").string();
  const int fd = ::mkstemp(path.data());
  if (fd < 0) throw franka::ModelException("libfranka: cannot create the model library's file");
  const bool written =
      ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
  ::close(fd);
  if (written) handle_ = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  const std::string error = handle_ ? "" : (written ? ::dlerror() : "short write");
  std::filesystem::remove(path);
  if (!handle_) throw franka::ModelException("libfranka: cannot load the model library: " + error);
  auto symbol = [this](const char* name) {
    void* s = ::dlsym(handle_, name);
    if (!s) {
      throw franka::ModelException(std::string("libfranka: symbol cannot be found: ") + name);
    }
    return s;
  };
  O_J_J1 = reinterpret_cast<PoseNoQ>(symbol("O_J_J1"));
  static constexpr const char* kNames[] = {"O_J_J2", "O_J_J3", "O_J_J4", "O_J_J5",
                                           "O_J_J6", "O_J_J7", "O_J_J8"};
  for (std::size_t i = 0; i < 7; ++i) O_J_J2_8[i] = reinterpret_cast<ofQ>(symbol(kNames[i]));
  O_J_J9 = reinterpret_cast<ofQEE>(symbol("O_J_J9"));
  c_NE = reinterpret_cast<Coriolis>(symbol("c_NE"));
}

WireModelLibrary::~WireModelLibrary() {
  if (handle_) ::dlclose(handle_);
}

}  // namespace franka_shim
