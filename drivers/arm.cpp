#include "drivers/arm.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hil::drivers {

Status Arm::checkCommand(const ArmCommand& command) const noexcept {
  for (double tau : command.tau_J) {
    if (!std::isfinite(tau)) return Status::Refused("commanded torque is not finite");
  }
  return Status::Ok();
}

void checkCollisionThresholds(const CollisionThresholds& t) {
  auto check = [](const auto& lower, const auto& upper, const char* what) {
    for (std::size_t i = 0; i < lower.size(); ++i) {
      if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || lower[i] < 0.0 ||
          upper[i] < lower[i]) {
        throw std::invalid_argument(std::string("setCollisionBehavior: ") + what + "[" +
                                    std::to_string(i) + "] needs 0 <= lower <= upper");
      }
    }
  };
  check(t.lower_torque, t.upper_torque, "torque");
  check(t.lower_force, t.upper_force, "force");
}

}  // namespace hil::drivers
