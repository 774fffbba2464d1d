// The SVH's device URI: the serial device the hand's USB adapter appears as.
//
//   svh:///dev/ttyUSB0        (an empty host, then the device's absolute path)
//
// The SVH protocol has no options the bench sets per device, so a query is refused.
#pragma once

#include <string>
#include <string_view>

namespace hil::drivers::svh {

struct SvhUriParse {
  bool ok{false};
  std::string error;  ///< why parsing failed (empty when ok)
  std::string path;   ///< the serial device, e.g. /dev/ttyUSB0
};

[[nodiscard]] SvhUriParse parseSvhUri(std::string_view text);

}  // namespace hil::drivers::svh
