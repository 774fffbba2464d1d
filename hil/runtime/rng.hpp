// runtime::Rng is sim::Rng (drivers/sim/rng.hpp): seeded random numbers, bit-identical on every
// platform. The class moved down to drivers/sim/ so the simulated devices can use it (drivers/
// may not include from hil/); this header keeps the old name for the link and the engine.
#pragma once

#include "drivers/sim/rng.hpp"

namespace hil::runtime {

using Rng = sim::Rng;

}  // namespace hil::runtime
