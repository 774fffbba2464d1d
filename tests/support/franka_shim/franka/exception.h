// STAND-IN FOR LIBFRANKA, FOR TESTS ONLY. libfranka is not in Debian and cannot be installed on
// the machines this bench is developed and tested on, so the tests compile the FCI driver
// against this header set instead. It declares the subset of libfranka 0.9's API that
// drivers/fci uses, with libfranka's namespaces, names, signatures, field names and types
// (checked against include/franka/*.h of libfranka 0.9.x), and nothing else. It carries
// libfranka's C++ API, not FCI's wire format: behind it is a test double backed by the
// bench's simulated Panda (tests/support/franka_shim/franka_shim.cpp). It is on the include
// path of the tests that use it only, never of the real build.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace franka {

struct Exception : public std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct NetworkException : public Exception {
  using Exception::Exception;
};
/// libfranka's also carries `const std::vector<franka::Record> log` (the last states and
/// commands); the driver reads only what(), so the shim leaves the log out.
struct ControlException : public Exception {
  explicit ControlException(const std::string& what) noexcept;
};
struct CommandException : public Exception {
  using Exception::Exception;
};
struct InvalidOperationException : public Exception {
  using Exception::Exception;
};
struct ModelException : public Exception {
  using Exception::Exception;
};
struct ProtocolException : public Exception {
  using Exception::Exception;
};
/// Thrown by Robot's constructor when the robot refuses the library's protocol version.
struct IncompatibleVersionException : public Exception {
  IncompatibleVersionException(uint16_t server_version, uint16_t library_version) noexcept;
  const uint16_t server_version;   // NOLINT(cppcoreguidelines-avoid-const-or-ref-data-members)
  const uint16_t library_version;  // NOLINT(cppcoreguidelines-avoid-const-or-ref-data-members)
};

}  // namespace franka
