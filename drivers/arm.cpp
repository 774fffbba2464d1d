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

void checkArmLoad(const ArmLoad& load) {
  if (!std::isfinite(load.mass) || load.mass < 0.0) {
    throw std::invalid_argument("setLoad: the mass must be finite and >= 0 kg");
  }
  for (double x : load.F_x_Cload) {
    if (!std::isfinite(x)) throw std::invalid_argument("setLoad: F_x_Cload is not finite");
  }
  for (double x : load.I_load) {
    if (!std::isfinite(x)) throw std::invalid_argument("setLoad: I_load is not finite");
  }
}

}  // namespace hil::drivers
