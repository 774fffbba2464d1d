// The common base of every device driver: a name, an explicit lifecycle, and the status that
// real-time calls return.
//
// Lifecycle (ros2_control's, reduced to what the bench needs):
//
//   kUnconfigured --configure()--> kInactive --activate()--> kActive
//         ^                           |  ^                      |
//         |                           |  +----deactivate()------+
//         +---------- (on a failed configure the device stays unconfigured)
//   any state --shutdown()--> kFinalized
//
//   kInactive: state can be read, commands are refused (Status kRefused).
//   kActive:   state can be read and commands are accepted. activate() re-synchronises the
//              held command to the measured state, so a device never resumes a stale setpoint.
//
// configure() and activate() run off the loop and may throw ConfigurationError (the message
// names the device). read() and write() of the device kinds run on the loop: they are noexcept,
// allocation-free and non-blocking, and report problems as a Status. A driver's own exception
// is caught at that boundary and turned into kFault, so none escapes into the loop.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "controllers/device_types.hpp"

namespace hil::drivers {

using controllers::TimeNs;

enum class Lifecycle : std::uint8_t { kUnconfigured, kInactive, kActive, kFinalized };
[[nodiscard]] std::string_view toString(Lifecycle lifecycle) noexcept;

enum class StatusCode : std::uint8_t {
  kOk,            ///< the call did what was asked
  kRefused,       ///< the command was not accepted (inactive, reflex, user stop, out of range)
  kFault,         ///< the device reports a fault; see reason
  kDisconnected,  ///< the device did not answer in time (or its transport is gone)
};
[[nodiscard]] std::string_view toString(StatusCode code) noexcept;

/// Result of a real-time call. `reason` points to a string with static storage duration, so
/// building a Status never allocates.
struct [[nodiscard]] Status {
  StatusCode code{StatusCode::kOk};
  const char* reason{""};

  [[nodiscard]] constexpr bool ok() const noexcept { return code == StatusCode::kOk; }
  static constexpr Status Ok() noexcept { return {}; }
  static constexpr Status Refused(const char* why) noexcept { return {StatusCode::kRefused, why}; }
  static constexpr Status Fault(const char* why) noexcept { return {StatusCode::kFault, why}; }
  static constexpr Status Disconnected(const char* why) noexcept {
    return {StatusCode::kDisconnected, why};
  }
};

/// Thrown by configure() and activate(); what() names the device and the cause.
class ConfigurationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Who clocks a device's loop.
enum class Clocking : std::uint8_t {
  /// The bench's clock (simulated time, or the absolute-deadline pacer) calls read/write.
  kBench,
  /// The device clocks itself and calls back into the bench every cycle (FCI's
  /// franka::Robot::control). See SelfClocked in drivers/arm.hpp.
  kSelf,
};

class Device {
 public:
  explicit Device(std::string name);
  virtual ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] Lifecycle lifecycle() const noexcept { return lifecycle_; }
  [[nodiscard]] bool active() const noexcept { return lifecycle_ == Lifecycle::kActive; }
  [[nodiscard]] virtual Clocking clocking() const noexcept { return Clocking::kBench; }

  /// Not real-time. kUnconfigured -> kInactive: opens the transport, reads parameters.
  /// @throws ConfigurationError (the device stays kUnconfigured) or if called in another state.
  void configure();
  /// Not real-time. kInactive -> kActive; the held command is set from the measured state.
  /// @throws ConfigurationError (the device stays kInactive) or if called in another state.
  void activate();
  /// kActive -> kInactive; a no-op in any other state. Never throws: fault handling calls it.
  void deactivate() noexcept;
  /// Any state -> kFinalized: closes the transport. Never throws.
  void shutdown() noexcept;

 protected:
  virtual void onConfigure() = 0;
  virtual void onActivate() = 0;
  virtual void onDeactivate() noexcept {}
  virtual void onShutdown() noexcept {}

 private:
  std::string name_;
  Lifecycle lifecycle_{Lifecycle::kUnconfigured};
};

/// Refusal every device kind returns for a command while not active.
inline constexpr const char* kRefusedInactive = "device is not active";
inline constexpr const char* kRefusedUnconfigured = "device is not configured";
/// Fault a driver's escaped exception is turned into at the read/write boundary.
inline constexpr const char* kFaultException = "driver threw an exception";

/// A device with a state to read each cycle. read() is the real-time boundary: it checks the
/// lifecycle and turns a driver's exception into kFault, so implementations write only doRead.
template <typename StateT>
class SensingDevice : public Device {
 public:
  using State = StateT;
  using Device::Device;

  /// Real-time. Fills `state` with the newest snapshot; works while inactive or active.
  [[nodiscard]] Status read(TimeNs now, State& state) noexcept {
    if (lifecycle() == Lifecycle::kUnconfigured || lifecycle() == Lifecycle::kFinalized) {
      return Status::Refused(kRefusedUnconfigured);
    }
    try {
      return doRead(now, state);
    } catch (...) {
      return Status::Fault(kFaultException);
    }
  }

 protected:
  [[nodiscard]] virtual Status doRead(TimeNs now, State& state) = 0;
};

/// A device that also takes a command each cycle. write() refuses while inactive, lets the
/// device kind refuse an invalid command (checkCommand), and catches like read().
template <typename StateT, typename CommandT>
class CommandedDevice : public SensingDevice<StateT> {
 public:
  using Command = CommandT;
  using SensingDevice<StateT>::SensingDevice;

  /// Real-time. Sends one command.
  [[nodiscard]] Status write(TimeNs now, const Command& command) noexcept {
    if (!this->active()) return Status::Refused(kRefusedInactive);
    try {
      if (Status s = checkCommand(command); !s.ok()) return s;
      return doWrite(now, command);
    } catch (...) {
      return Status::Fault(kFaultException);
    }
  }

 protected:
  /// Real-time. The device kind's own validity rule (ranges, finiteness); default: accept.
  [[nodiscard]] virtual Status checkCommand(const Command& /*command*/) const noexcept {
    return Status::Ok();
  }
  [[nodiscard]] virtual Status doWrite(TimeNs now, const Command& command) = 0;
};

}  // namespace hil::drivers
