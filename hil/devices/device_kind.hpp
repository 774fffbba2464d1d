// The four kinds of device a station is built from (DESIGN.md): what a scenario's `stations`
// block binds per side, and what a registry entry's driver is.
#pragma once

#include <cstdint>

namespace hil::devices {

enum class DeviceKind : std::uint8_t { kArm, kFt, kGlove, kHand };

}  // namespace hil::devices
