// The bundle of libfranka 0.9 types FciArmT is instantiated with, and FciArm itself.
//
// This is the one driver header that includes libfranka. It is compiled only where a
// <franka/...> header set is on the include path: libfranka 0.9's own (the hil_fci target,
// built when CMake finds Franka 0.9), or, in the tests, the API-shaped stand-in under
// tests/support/franka_shim/ (never on the real build's include path).
#pragma once

#include <franka/control_types.h>
#include <franka/duration.h>
#include <franka/exception.h>
#include <franka/lowpass_filter.h>
#include <franka/model.h>
#include <franka/robot.h>
#include <franka/robot_state.h>

#include "drivers/fci/fci_arm.hpp"

namespace hil::drivers::fci {

struct FrankaApi {
  using Robot = franka::Robot;
  using RobotState = franka::RobotState;
  using Torques = franka::Torques;
  using Model = franka::Model;
  using Frame = franka::Frame;
  using Duration = franka::Duration;
  using RealtimeConfig = franka::RealtimeConfig;
  using Exception = franka::Exception;
  using ControlException = franka::ControlException;
  using NetworkException = franka::NetworkException;
  static Torques motionFinished(const Torques& torques) noexcept {
    return franka::MotionFinished(torques);
  }
};

static_assert(kCutoffOffHz == franka::kMaxCutoffFrequency,
              "fci_uri.hpp's 'filter off' must be libfranka's kMaxCutoffFrequency");

using FciArm = FciArmT<FrankaApi>;

}  // namespace hil::drivers::fci
