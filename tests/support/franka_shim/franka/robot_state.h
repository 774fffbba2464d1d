// STAND-IN FOR LIBFRANKA, FOR TESTS ONLY. libfranka is not in Debian and cannot be installed on
// the machines this bench is developed and tested on, so the tests compile the FCI driver
// against this header set instead. It declares the subset of libfranka 0.9's API that
// drivers/fci uses, with libfranka's namespaces, names, signatures, field names and types
// (checked against include/franka/*.h of libfranka 0.9.x), and nothing else. It carries
// libfranka's C++ API, not FCI's wire format: behind it is a test double backed by the
// bench's simulated Panda (tests/support/franka_shim/franka_shim.cpp). It is on the include
// path of the tests that use it only, never of the real build.
#pragma once

#include <array>

#include <franka/duration.h>
#include <franka/errors.h>

namespace franka {

enum class RobotMode {
  kOther,
  kIdle,
  kMove,
  kGuiding,
  kReflex,
  kUserStopped,
  kAutomaticErrorRecovery
};

/// The fields of libfranka 0.9.2's RobotState that the driver maps or franka::Model reads, in
/// libfranka's order and with its types (a subset: the desired and commanded fields, elbow,
/// theta, dtheta and the frames F_T_NE, NE_T_EE are left out). Units as libfranka's: rad, rad/s,
/// Nm, Nm/s, m, N, kg, kg m^2. In-process (sim_robot.hpp) the frames and loads stay zero (the
/// stand-in's model there carries its own); over the wire (wire_robot.hpp) they are the
/// server's, and m_total, I_total, F_x_Ctotal are derived from them as libfranka derives them.
struct RobotState {
  std::array<double, 16> O_T_EE{};  // NOLINT(readability-identifier-naming)
  std::array<double, 16> F_T_EE{};  // NOLINT(readability-identifier-naming)
  std::array<double, 16> EE_T_K{};  // NOLINT(readability-identifier-naming)
  double m_ee{};
  std::array<double, 9> I_ee{};     // NOLINT(readability-identifier-naming)
  std::array<double, 3> F_x_Cee{};  // NOLINT(readability-identifier-naming)
  double m_load{};
  std::array<double, 9> I_load{};     // NOLINT(readability-identifier-naming)
  std::array<double, 3> F_x_Cload{};  // NOLINT(readability-identifier-naming)
  double m_total{};
  std::array<double, 9> I_total{};     // NOLINT(readability-identifier-naming)
  std::array<double, 3> F_x_Ctotal{};  // NOLINT(readability-identifier-naming)
  std::array<double, 7> tau_J{};       // NOLINT(readability-identifier-naming)
  std::array<double, 7> tau_J_d{};     // NOLINT(readability-identifier-naming)
  std::array<double, 7> dtau_J{};      // NOLINT(readability-identifier-naming)
  std::array<double, 7> q{};
  std::array<double, 7> dq{};
  std::array<double, 7> joint_contact{};
  std::array<double, 6> cartesian_contact{};
  std::array<double, 7> joint_collision{};
  std::array<double, 6> cartesian_collision{};
  std::array<double, 7> tau_ext_hat_filtered{};
  std::array<double, 6> O_F_ext_hat_K{};  // NOLINT(readability-identifier-naming)
  std::array<double, 6> K_F_ext_hat_K{};  // NOLINT(readability-identifier-naming)
  std::array<double, 3> O_ddP_O{};        // NOLINT(readability-identifier-naming)
  Errors current_errors{};
  Errors last_motion_errors{};
  double control_command_success_rate{};
  RobotMode robot_mode = RobotMode::kUserStopped;
  Duration time{};
};

}  // namespace franka
