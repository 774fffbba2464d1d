// The SenseGlove's device URI and the serial-port permission check, both without SGCore (so
// validation and the tests work on machines that do not have it):
//
//   senseglove://right|left[/][?port=/dev/ttyACMn]
//
// right/left picks the glove by handedness, as SGCore's GetSenseGlove(rightHanded, glove) does.
// port (optional) names the glove's USB serial device; the driver checks that this process may
// open it before asking the SDK, because a port the user may not open shows up in SGCore only
// as "no glove found". Without port, every /dev/ttyACM* present is checked.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace hil::drivers::senseglove {

struct GloveEndpoint {
  bool right_handed{true};
  std::string port;  ///< "" : check every /dev/ttyACM*
};

struct GloveUriParse {
  bool ok{false};
  std::string error;
  GloveEndpoint endpoint;
};

[[nodiscard]] GloveUriParse parseGloveUri(std::string_view uri);

/// access(2)'s shape, injectable so tests can play a port the process may not open (a test
/// running as root could not otherwise: root passes every permission check).
using AccessFn = int (*)(const char* path, int mode);

struct SerialCheck {
  bool ok{true};
  std::string error;  ///< what is wrong and what to do about it (empty when ok)
};

/// Checks read and write access to each path. A named port must exist; of the ports found by
/// globbing (`required` false) it is enough that one is usable, and none existing is fine (the
/// glove may be on Bluetooth). EACCES/EPERM explain the dialout group.
[[nodiscard]] SerialCheck checkSerialAccess(const std::vector<std::string>& paths, bool required,
                                            AccessFn access_fn);

/// The /dev/ttyACM* devices present now, sorted.
[[nodiscard]] std::vector<std::string> usbSerialPorts();

}  // namespace hil::drivers::senseglove
