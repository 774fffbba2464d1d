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
#include <initializer_list>

namespace franka {

enum class ControllerMode { kJointImpedance, kCartesianImpedance };
enum class RealtimeConfig { kEnforce, kIgnore };

struct Finishable {
  bool motion_finished = false;
};

/// Joint-level torque commands without gravity and friction [Nm].
class Torques : public Finishable {
 public:
  Torques(const std::array<double, 7>& torques) noexcept;  // NOLINT(google-explicit-constructor)
  Torques(std::initializer_list<double> torques);
  std::array<double, 7> tau_J{};  // NOLINT(readability-identifier-naming)
};

/// The command with motion_finished set: control() ends after sending it.
Torques MotionFinished(const Torques& command);  // NOLINT(readability-identifier-naming)

}  // namespace franka
