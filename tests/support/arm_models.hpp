// The arm model the controller tests and benchmarks share, built once per process: a model is
// immutable, so every test, controller and thread may use the same one with data of its own.
#pragma once

#include <memory>

#include "controllers/arm_model.hpp"

namespace hil::test {

/// fixtures/urdf/panda_ft_hand.urdf, chain panda_link0 -> hand_frame (the sensor frame on it).
inline const std::shared_ptr<const controllers::ArmModel>& pandaFtHandModel() {
  static const std::shared_ptr<const controllers::ArmModel> model =
      std::make_shared<const controllers::ArmModel>(controllers::ArmModel::fromFile(
          HIL_SOURCE_DIR "/fixtures/urdf/panda_ft_hand.urdf", "panda_link0", "hand_frame"));
  return model;
}

}  // namespace hil::test
