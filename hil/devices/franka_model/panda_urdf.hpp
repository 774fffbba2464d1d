// The bench's Panda URDF (fixtures/urdf/panda.urdf), embedded in the model library when it is
// built (embed_urdf.cmake), so the library reads no file where it is loaded.
#pragma once

#include <string_view>

namespace hil::franka_model {

/// The URDF's text.
[[nodiscard]] std::string_view pandaUrdf() noexcept;

}  // namespace hil::franka_model
