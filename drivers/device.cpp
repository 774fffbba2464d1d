#include "drivers/device.hpp"

#include <exception>
#include <utility>

namespace hil::drivers {

std::string_view toString(Lifecycle lifecycle) noexcept {
  switch (lifecycle) {
    case Lifecycle::kUnconfigured: return "unconfigured";
    case Lifecycle::kInactive: return "inactive";
    case Lifecycle::kActive: return "active";
    case Lifecycle::kFinalized: return "finalized";
  }
  return "?";
}

std::string_view toString(StatusCode code) noexcept {
  switch (code) {
    case StatusCode::kOk: return "ok";
    case StatusCode::kRefused: return "refused";
    case StatusCode::kFault: return "fault";
    case StatusCode::kDisconnected: return "disconnected";
  }
  return "?";
}

Device::Device(std::string name) : name_(std::move(name)) {}

namespace {
[[noreturn]] void throwWrongState(const std::string& device, std::string_view call,
                                  Lifecycle state) {
  throw ConfigurationError(device + ": " + std::string(call) + "() called while " +
                           std::string(toString(state)));
}

// Re-throws any exception from a lifecycle hook as a ConfigurationError that names the device.
template <typename Hook>
void runHook(const std::string& device, std::string_view call, Hook&& hook) {
  try {
    hook();
  } catch (const ConfigurationError& e) {
    const std::string what = e.what();
    if (what.rfind(device + ":", 0) == 0) throw;  // already names the device
    throw ConfigurationError(device + ": " + what);
  } catch (const std::exception& e) {
    throw ConfigurationError(device + ": " + std::string(call) + " failed: " + e.what());
  }
}
}  // namespace

void Device::configure() {
  if (lifecycle_ != Lifecycle::kUnconfigured) throwWrongState(name_, "configure", lifecycle_);
  runHook(name_, "configure", [this] { onConfigure(); });
  lifecycle_ = Lifecycle::kInactive;
}

void Device::activate() {
  if (lifecycle_ != Lifecycle::kInactive) throwWrongState(name_, "activate", lifecycle_);
  runHook(name_, "activate", [this] { onActivate(); });
  lifecycle_ = Lifecycle::kActive;
}

void Device::deactivate() noexcept {
  if (lifecycle_ != Lifecycle::kActive) return;
  onDeactivate();
  lifecycle_ = Lifecycle::kInactive;
}

void Device::shutdown() noexcept {
  if (lifecycle_ == Lifecycle::kFinalized) return;
  deactivate();
  onShutdown();
  lifecycle_ = Lifecycle::kFinalized;
}

}  // namespace hil::drivers
