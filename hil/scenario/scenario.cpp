#include "hil/scenario/scenario.hpp"

#include "drivers/device_uri.hpp"

#include <type_traits>

namespace hil::scenario {

const char* toString(Station station) noexcept {
  return station == Station::kOperator ? "operator" : "avatar";
}

const char* toString(Side side) noexcept { return side == Side::kLeft ? "left" : "right"; }

const char* toString(DeviceKind kind) noexcept {
  switch (kind) {
    case DeviceKind::kArm: return "arm";
    case DeviceKind::kFt: return "ft";
    case DeviceKind::kGlove: return "glove";
    case DeviceKind::kHand: return "hand";
  }
  return "?";
}

std::string DeviceBinding::scheme() const {
  if (kind != Kind::kReal) return {};
  return drivers::uriScheme(uri);
}

const DeviceBinding& Stations::binding(Station station, Side side, DeviceKind kind) const noexcept {
  const StationDevices& devices = of(station);
  const auto s = static_cast<std::size_t>(side);
  switch (kind) {
    case DeviceKind::kArm: return devices.arms[s];
    case DeviceKind::kFt: return devices.ft[s];
    case DeviceKind::kGlove: return devices.gloves[s];
    case DeviceKind::kHand: return devices.hands[s];
  }
  return devices.arms[s];
}

namespace {
template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;
}  // namespace

const char* actionName(const Action& action) noexcept {
  return std::visit(Overloaded{
                        [](const PushAction&) { return "push"; },
                        [](const SpawnAction&) { return "spawn"; },
                        [](const MoveAction&) { return "move"; },
                        [](const LinkOutageAction&) { return "link_outage"; },
                        [](const LinkChangeAction&) { return "link"; },
                        [](const SensorFaultAction&) { return "sensor_fault"; },
                        [](const DeviceFaultAction&) { return "device_fault"; },
                        [](const UserStopAction&) { return "user_stop"; },
                        [](const UserReleaseAction&) { return "user_release"; },
                        [](const CollisionThresholdsAction&) { return "collision_thresholds"; },
                        [](const ControllerStallAction&) { return "controller_stall"; },
                        [](const MarkAction&) { return "mark"; },
                    },
                    action);
}

std::optional<double> actionDuration(const Action& action) noexcept {
  return std::visit(
      [](const auto& a) -> std::optional<double> {
        using A = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<A, PushAction> || std::is_same_v<A, LinkOutageAction> ||
                      std::is_same_v<A, ControllerStallAction>) {
          return a.duration;
        } else if constexpr (std::is_same_v<A, MoveAction>) {
          return a.duration;
        } else if constexpr (std::is_same_v<A, LinkChangeAction> ||
                             std::is_same_v<A, SensorFaultAction> ||
                             std::is_same_v<A, DeviceFaultAction> ||
                             std::is_same_v<A, MarkAction>) {
          return a.duration;
        } else {
          return std::nullopt;
        }
      },
      action);
}

const char* criterionTypeName(const CriterionSpec& spec) noexcept {
  return std::visit(Overloaded{
                        [](const ReflexCriterion&) { return "reflex"; },
                        [](const NoReflexCriterion&) { return "no_reflex"; },
                        [](const RecoveredCriterion&) { return "recovered"; },
                        [](const TrackingCriterion&) { return "tracking"; },
                        [](const HoldsPoseCriterion&) { return "holds_pose"; },
                        [](const FeedbackCriterion&) { return "feedback"; },
                        [](const BrakeCriterion&) { return "brake"; },
                        [](const WithinLimitsCriterion&) { return "within_limits"; },
                        [](const GraspCriterion&) { return "grasp"; },
                        [](const ObjectPoseCriterion&) { return "object_pose"; },
                        [](const SignalCriterion&) { return "signal"; },
                        [](const LeadCriterion&) { return "lead"; },
                    },
                    spec);
}

const Event* Scenario::findEvent(std::string_view id) const noexcept {
  for (const Event& event : events) {
    if (event.id == id) return &event;
  }
  return nullptr;
}

}  // namespace hil::scenario
