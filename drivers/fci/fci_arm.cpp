// The FCI arm driver instantiated with libfranka 0.9's own types (built only with libfranka).
#include "drivers/fci/franka_api.hpp"

namespace hil::drivers::fci {

template class FciArmT<FrankaApi>;

}  // namespace hil::drivers::fci
