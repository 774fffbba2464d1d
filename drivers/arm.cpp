#include "drivers/arm.hpp"

#include <cmath>

namespace hil::drivers {

Status Arm::checkCommand(const ArmCommand& command) const noexcept {
  for (double tau : command.tau_J) {
    if (!std::isfinite(tau)) return Status::Refused("commanded torque is not finite");
  }
  return Status::Ok();
}

}  // namespace hil::drivers
