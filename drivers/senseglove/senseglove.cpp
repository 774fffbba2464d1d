// The SenseGlove driver instantiated with SGCore's own types (built only with SGCore).
#include "drivers/senseglove/sgcore_api.hpp"

namespace hil::drivers::senseglove {

template class SenseGloveT<SgcoreApi>;

}  // namespace hil::drivers::senseglove
