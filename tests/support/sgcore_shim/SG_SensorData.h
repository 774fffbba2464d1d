// STAND-IN FOR SGCORE, FOR TESTS ONLY. SenseGlove's SGCore is a closed binary SDK that Debian
// does not package and that cannot be installed where this bench is developed and tested, so
// the tests compile the SenseGlove driver against this header set instead. It declares the
// subset of SGCore v1.x's C++ API that drivers/senseglove uses, with SGCore's namespaces,
// names and signatures (checked against SenseGlove-API's Core/SGCoreCpp/incl headers), and
// nothing else. It carries SGCore's C++ API, not the glove's serial protocol (which is under
// NDA): behind it is a test double backed by the bench's simulated glove
// (sgcore_shim.cpp here). It is on the include path of the tests that use it only.
#pragma once

#include <vector>

#include "SGCore.h"

namespace SGCore {
namespace SG {

struct SGCORE_API SG_SensorData {
  /// Glove angles in radians, by finger (thumb..pinky), proximal to distal.
  std::vector<std::vector<float>> sensorAngles;
  SG_SensorData();
};

}  // namespace SG
}  // namespace SGCore
