#include "hil/scenario/signals.hpp"

#include "hil/devices/registry.hpp"

#include <algorithm>
#include <array>

namespace hil::scenario {
namespace {

constexpr auto kOp = SignalScope::kOperator;
constexpr auto kAv = SignalScope::kAvatar;
constexpr auto kBoth = SignalScope::kBoth;
constexpr auto kHuman = SignalScope::kSimulatedHuman;
constexpr auto kLink = SignalScope::kLink;

// Rates: arm loops 1 kHz and F/T sensors 500 Hz (the paper); hands and gloves are recorded at
// 100 Hz, the rate their drivers are polled at; the link and the modelled human run with the
// 1 kHz loops. Keep in step with the table in scenarios/README.md.
constexpr std::array kTable{
    SignalSpec{"arm", "q", 7, "rad", 1000, kBoth, "measured joint positions"},
    SignalSpec{"arm", "dq", 7, "rad/s", 1000, kBoth, "measured joint velocities"},
    SignalSpec{"arm", "tau_J", 7, "Nm", 1000, kBoth, "measured joint torques"},
    SignalSpec{"arm", "tau_c", 7, "Nm", 1000, kBoth,
               "commanded joint torques, gravity excluded (FCI)"},
    SignalSpec{"arm", "tau_ext", 7, "Nm", 1000, kBoth,
               "estimated external joint torques (FCI tau_ext_hat_filtered)"},
    SignalSpec{"arm", "mode", 1, "enum", 1000, kBoth,
               "robot mode: 0 other, 1 idle, 2 move, 3 guiding, 4 reflex, 5 user_stopped, "
               "6 automatic_error_recovery"},
    SignalSpec{"arm", "palm_pose", 7, "m, -", 1000, kBoth,
               "palm-centre pose in the station frame: x y z [m], quaternion x y z w"},
    SignalSpec{"arm", "palm_pose_d", 7, "m, -", 1000, kAv,
               "palm-centre target as received from the operator: x y z [m], quaternion x y z w"},
    SignalSpec{"arm", "controller_mode", 1, "enum", 1000, kAv,
               "avatar controller: 0 hold, 1 init, 2 teleop, 3 stopped, 4 recovering"},
    SignalSpec{"ft", "wrench", 6, "N, Nm", 500, kBoth,
               "calibrated, low-passed wrench in the palm frame: force x y z, torque x y z"},
    SignalSpec{"ft", "wrench_raw", 6, "N, Nm", 500, kBoth,
               "wrench as the sensor reports it, sensor frame"},
    SignalSpec{"hand", "position", 0, "rad", 100, kAv, "channel positions from the soft stop"},
    SignalSpec{"hand", "position_c", 0, "rad", 100, kAv, "commanded channel positions"},
    SignalSpec{"hand", "current", 0, "A", 100, kAv, "channel motor currents"},
    SignalSpec{"glove", "angle", 20, "rad", 100, kOp,
               "finger joint angles, finger-major (index f*4 + j), thumb first"},
    SignalSpec{"glove", "flexion", 5, "1", 100, kOp,
               "finger flexion 0 open .. 1 closed, thumb .. pinky"},
    SignalSpec{"glove", "brake", 5, "0/1", 100, kOp, "brake commands, thumb .. pinky"},
    SignalSpec{"glove", "brake_engaged", 5, "0/1", 100, kOp, "brakes as the glove reports them"},
    SignalSpec{"human", "force", 3, "N", 1000, kHuman,
               "force of the modelled hand on the handle, station frame"},
    SignalSpec{"human", "torque", 3, "Nm", 1000, kHuman,
               "torque of the modelled hand on the handle, station frame"},
    SignalSpec{"human", "target", 7, "m, -", 1000, kHuman,
               "scripted palm target: x y z [m], quaternion x y z w"},
    SignalSpec{"human", "flexion", 5, "1", 1000, kHuman, "scripted finger flexion"},
    SignalSpec{"ctrl", "tau_cmd", 7, "Nm", 1000, kOp,
               "operator controller: J^T F, the operator's wrist wrench in H, before alpha"},
    SignalSpec{"ctrl", "tau_h", 7, "Nm", 1000, kOp,
               "operator controller: J^T F_avatar, the rendered avatar wrench"},
    SignalSpec{"ctrl", "tau_lo", 7, "Nm", 1000, kOp,
               "operator controller: the operator arm's own joint-limit avoidance"},
    SignalSpec{"ctrl", "tau_la", 7, "Nm", 1000, kOp,
               "operator controller: limit avoidance of the predictive avatar model, mapped "
               "onto the operator arm"},
    SignalSpec{"ctrl", "tau_no", 7, "Nm", 1000, kOp, "operator controller: null-space pull"},
    SignalSpec{"ctrl", "tau_co", 7, "Nm", 1000, kOp, "operator controller: Coriolis"},
    SignalSpec{"ctrl", "alpha", 7, "1", 1000, kOp,
               "operator controller: per-joint scale of tau_cmd near a limit, 0 .. 1; "
               "tau_o = alpha tau_cmd + tau_h + tau_lo + tau_la + tau_no + tau_co"},
    SignalSpec{"ctrl", "q_avatar_pred", 7, "rad", 1000, kOp,
               "operator controller: predicted avatar joints (NaN without a prediction)"},
    SignalSpec{"ctrl", "q_avatar", 7, "rad", 1000, kOp,
               "operator controller: measured avatar joints as received, the predictive "
               "model's input (NaN without fresh avatar joints)"},
    SignalSpec{"ctrl", "tau_cmd", 7, "Nm", 1000, kAv,
               "avatar controller: Cartesian impedance toward the command (teleop); "
               "tau_a = tau_cmd + tau_init + tau_na + tau_ca"},
    SignalSpec{"ctrl", "tau_init", 7, "Nm", 1000, kAv,
               "avatar controller: the same law toward the held or fading pose (hold, init)"},
    SignalSpec{"ctrl", "tau_na", 7, "Nm", 1000, kAv, "avatar controller: null-space pull"},
    SignalSpec{"ctrl", "tau_ca", 7, "Nm", 1000, kAv, "avatar controller: Coriolis"},
    SignalSpec{"ctrl", "state", 1, "enum", 1000, kAv,
               "avatar controller state: 0 hold, 1 init, 2 teleop, 3 stopped, 4 recovering"},
    SignalSpec{"link", "delay", 1, "s", 1000, kLink,
               "age of the newest message the receiver has (since it was sent)"},
    SignalSpec{"link", "latency", 1, "s", 1000, kLink,
               "one-way latency of the newest message delivered, either side (the larger), "
               "from sending to delivery; over UDP from the endpoint's clock estimate (NaN "
               "before the first message, and over UDP in the sender's process)"},
    SignalSpec{"link", "outage", 1, "0/1", 1000, kLink, "1 while an outage holds"},
    SignalSpec{"link", "sent", 1, "count", 1000, kLink, "messages sent so far"},
    SignalSpec{"link", "delivered", 1, "count", 1000, kLink, "messages delivered so far"},
    SignalSpec{"link", "lost", 1, "count", 1000, kLink, "messages dropped so far"},
};

bool has(SignalScope scope, SignalScope bit) {
  return (static_cast<unsigned>(scope) & static_cast<unsigned>(bit)) != 0U;
}

std::optional<DeviceKind> deviceOf(std::string_view device) {
  if (device == "arm") return DeviceKind::kArm;
  if (device == "ft") return DeviceKind::kFt;
  if (device == "glove") return DeviceKind::kGlove;
  if (device == "hand") return DeviceKind::kHand;
  if (device == "ctrl") return DeviceKind::kArm;  // a station side's controller runs its arm
  return std::nullopt;
}

SignalInfo info(std::string name, const SignalSpec& spec, std::size_t size) {
  return SignalInfo{std::move(name), size, std::string(spec.unit), spec.rate_hz,
                    std::string(spec.description)};
}

std::vector<std::string_view> split(std::string_view name) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const auto slash = name.find('/', start);
    parts.push_back(name.substr(start, slash == std::string_view::npos ? slash : slash - start));
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return parts;
}

std::string quantitiesOf(std::string_view device) {
  std::vector<std::string_view> seen;  // tau_cmd is a quantity of both stations' controllers
  std::string list;
  for (const SignalSpec& spec : kTable) {
    if (spec.device != device) continue;
    if (std::find(seen.begin(), seen.end(), spec.quantity) != seen.end()) continue;
    seen.push_back(spec.quantity);
    if (!list.empty()) list += ", ";
    list += spec.quantity;
  }
  return list;
}

}  // namespace

std::span<const SignalSpec> signalTable() noexcept { return kTable; }

std::size_t handChannels(const DeviceBinding& binding, Side side) {
  if (binding.kind == DeviceBinding::Kind::kReal) {
    const devices::DeviceEntry* entry = devices::findDeviceForUri(binding.uri);
    return entry ? entry->channels : 0;
  }
  return side == Side::kRight ? 9 : 5;
}

std::vector<SignalInfo> listSignals(const Stations& stations) {
  std::vector<SignalInfo> out;
  for (const Station station : kStations) {
    const SignalScope station_bit = station == Station::kOperator ? kOp : kAv;
    for (const Side side : kSides) {
      const std::string prefix = std::string(toString(station)) + "/" + toString(side) + "/";
      for (const SignalSpec& spec : kTable) {
        if (spec.device == "human") {
          const bool simulated_arm =
              stations.binding(Station::kOperator, side, DeviceKind::kArm).simulated();
          if (station == Station::kOperator && has(spec.scope, kHuman) && simulated_arm) {
            out.push_back(info(prefix + "human/" + std::string(spec.quantity), spec, spec.size));
          }
          continue;
        }
        const auto kind = deviceOf(spec.device);
        if (!kind || !has(spec.scope, station_bit)) continue;
        const DeviceBinding& binding = stations.binding(station, side, *kind);
        if (!binding.present()) continue;
        const std::size_t size = spec.size == 0 ? handChannels(binding, side) : spec.size;
        out.push_back(
            info(prefix + std::string(spec.device) + "/" + std::string(spec.quantity), spec, size));
      }
    }
  }
  for (const char* direction : {"up", "down"}) {
    for (const SignalSpec& spec : kTable) {
      if (spec.device != "link") continue;
      out.push_back(info(std::string("link/") + direction + "/" + std::string(spec.quantity), spec,
                         spec.size));
    }
  }
  std::sort(out.begin(), out.end(),
            [](const SignalInfo& a, const SignalInfo& b) { return a.name < b.name; });
  return out;
}

std::optional<std::string> signalNameError(std::string_view name) {
  const auto parts = split(name);
  const auto known = [](std::string_view device, std::string_view quantity) {
    return std::any_of(kTable.begin(), kTable.end(), [&](const SignalSpec& spec) {
      return spec.device == device && spec.quantity == quantity;
    });
  };
  if (!parts.empty() && parts[0] == "link") {
    if (parts.size() != 3 || (parts[1] != "up" && parts[1] != "down")) {
      return "a link signal is link/up/<quantity> or link/down/<quantity>";
    }
    if (!known("link", parts[2])) {
      return "unknown link quantity '" + std::string(parts[2]) +
             "' (known: " + quantitiesOf("link") + ")";
    }
    return std::nullopt;
  }
  if (parts.size() != 4) {
    return "a signal is named <station>/<side>/<device>/<quantity> (e.g. avatar/right/arm/q) "
           "or link/up|down/<quantity>";
  }
  if (parts[0] != "operator" && parts[0] != "avatar") {
    return "unknown station '" + std::string(parts[0]) + "' (operator or avatar)";
  }
  if (parts[1] != "left" && parts[1] != "right") {
    return "unknown side '" + std::string(parts[1]) + "' (left or right)";
  }
  const std::string_view device = parts[2];
  if (device != "arm" && device != "ft" && device != "glove" && device != "hand" &&
      device != "human" && device != "ctrl") {
    return "unknown device '" + std::string(device) + "' (arm, ft, glove, hand, human, ctrl)";
  }
  if (!known(device, parts[3])) {
    return "unknown " + std::string(device) + " quantity '" + std::string(parts[3]) +
           "' (known: " + quantitiesOf(device) + ")";
  }
  return std::nullopt;
}

}  // namespace hil::scenario
