// The scenario's actions (SCENARIOS.md, "events"): for each, what firing it does (start*) and,
// for those that last, what it does every cycle while in force (*Step) and at its end. Called
// from the loop: nothing here allocates or blocks; what a driver documents as blocking
// (setCollisionBehavior) is queued and applied after the cycle (applyDeviceSettings).
#include <Eigen/Geometry>
#include <algorithm>
#include <variant>

#include "controllers/pose_math.hpp"
#include "hil/engine/bench.hpp"

namespace hil::engine {

namespace {

/// Whether a link action on `direction` applies to the up (true) or down (false) direction.
bool appliesTo(scenario::LinkDirection direction, bool up) noexcept {
  return direction == scenario::LinkDirection::kBoth ||
         (direction == scenario::LinkDirection::kUp) == up;
}

/// Roll, pitch, yaw [rad] about the fixed x, y, z axes, as the scenario's rpy keys mean.
Eigen::Matrix3d fromRpy(const std::array<double, 3>& rpy) {
  return (Eigen::AngleAxisd(rpy[2], Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

void Bench::fire(EventState& e, TimeNs now) noexcept {
  e.fired = true;
  const std::size_t i = static_cast<std::size_t>(&e - events_.data());
  // In a real-time run the world loop keeps its own times (the supervisor's copy is what the
  // criteria read) and the supervisor tells the observer.
  EventTimes& times = threaded_ ? w_times_ : event_times_;
  times.fired[i] = static_cast<double>(now) * 1e-9;
  if (!threaded_ && observer_) {  // threaded: observer_ is the supervisor's
    try {
      observer_->onEvent(e.event->id, event_times_.fired[i]);
    } catch (...) {
      // An observer's failure (a frame that could not be rendered) never stops the run.
    }
  }
  const std::optional<double> d = scenario::actionDuration(e.event->action);
  e.end_at = d ? now + toNs(*d) : kForever;
  if (d) times.ends[i] = static_cast<double>(e.end_at) * 1e-9;
  std::visit(
      [&](const auto& a) {
        using T = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<T, scenario::SpawnAction>) {
          startSpawn(e, a);
        } else if constexpr (std::is_same_v<T, scenario::MoveAction>) {
          startMove(e);
        } else if constexpr (std::is_same_v<T, scenario::LinkOutageAction>) {
          startLinkOutage(e, a, now);
        } else if constexpr (std::is_same_v<T, scenario::LinkChangeAction>) {
          startLinkChange(e, a);
        } else if constexpr (std::is_same_v<T, scenario::SensorFaultAction>) {
          startSensorFault(e, a, now);
        } else if constexpr (std::is_same_v<T, scenario::DeviceFaultAction>) {
          startDeviceFault(e, a, now);
        } else if constexpr (std::is_same_v<T, scenario::UserStopAction>) {
          startUserStop(a.arm, true);
        } else if constexpr (std::is_same_v<T, scenario::UserReleaseAction>) {
          startUserStop(a.arm, false);
        } else if constexpr (std::is_same_v<T, scenario::CollisionThresholdsAction>) {
          startCollisionThresholds(a);
        } else if constexpr (std::is_same_v<T, scenario::ControllerStallAction>) {
          startControllerStall(e, a);
        }
        // A push acts while in force only (pushStep).
      },
      e.event->action);
}

void Bench::applyActions(TimeNs now) noexcept {
  for (EventState& e : events_) {
    if (!e.fired) continue;
    const auto* move = std::get_if<scenario::MoveAction>(&e.event->action);
    if (now >= e.end_at) {
      if (e.restore_pending) endLinkChange(e);
      if (move) moveStep(e, *move, now);  // the step that lands on the goal
      continue;
    }
    if (const auto* push = std::get_if<scenario::PushAction>(&e.event->action)) {
      pushStep(e, *push);
    } else if (move) {
      moveStep(e, *move, now);
    }
  }
}

void Bench::applyDeviceSettings() noexcept {
  for (auto& s : slots_) {
    if (!s || !s->pending_thresholds) continue;
    try {
      s->arm->setCollisionBehavior(*s->pending_thresholds);
    } catch (...) {
      // A driver that refuses keeps its thresholds; the criteria will show it.
    }
    s->pending_thresholds.reset();
  }
}

// --- starting an action ----------------------------------------------------------------------

void Bench::startSpawn(EventState& e, const scenario::SpawnAction& a) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = fromRpy(a.rpy);
  X.translation() = Vector3d(a.xyz[0], a.xyz[1], a.xyz[2]);
  e.body.world->spawnObject(e.body.id, X);
}

void Bench::startMove(EventState& e) { e.X_start = e.body.world->pose(e.body.id); }

void Bench::startLinkOutage(const EventState& e, const scenario::LinkOutageAction& a, TimeNs now) {
  for (int up = 0; up < 2; ++up) {
    if (!appliesTo(a.direction, up == 1)) continue;
    outage_from_[static_cast<std::size_t>(up)] = now;
    outage_until_[static_cast<std::size_t>(up)] = e.end_at;
    for (Side side : scenario::kSides) {
      if (up) {
        up_[idx(side)]->setOutage(now, e.end_at);
      } else {
        down_[idx(side)]->setOutage(now, e.end_at);
      }
    }
  }
  if (role_) syncStationImpairment();
}

void Bench::startLinkChange(EventState& e, const scenario::LinkChangeAction& a) {
  for (int up = 0; up < 2; ++up) {
    if (!appliesTo(a.direction, up == 1)) continue;
    for (Side side : scenario::kSides) {
      link::LinkParams p = up ? up_[idx(side)]->params() : down_[idx(side)]->params();
      if (a.latency) p.latency = *a.latency;
      if (a.jitter) p.jitter = *a.jitter;
      if (a.loss) p.loss = *a.loss;
      if (a.reorder) p.reorder = *a.reorder;
      if (up) {
        up_[idx(side)]->setParams(p);
      } else {
        down_[idx(side)]->setParams(p);
      }
    }
  }
  e.restore_pending = a.duration.has_value();
  if (role_) syncStationImpairment();
}

FaultState& Bench::faultsOf(ArmSlot& s, DeviceKind kind) noexcept {
  switch (kind) {
    case DeviceKind::kFt: return *s.ft_faults;
    case DeviceKind::kHand: return *s.hand_faults;
    case DeviceKind::kGlove: return *s.glove_faults;
    case DeviceKind::kArm: break;
  }
  return *s.arm_faults;
}

void Bench::startSensorFault(const EventState& e, const scenario::SensorFaultAction& a,
                             TimeNs now) {
  ArmSlot* s = slot(a.sensor.station, a.sensor.side);
  faultsOf(*s, a.sensor.kind).setSensorFault(a.kind, a.value, now, e.end_at);
}

void Bench::startDeviceFault(const EventState& e, const scenario::DeviceFaultAction& a,
                             TimeNs now) {
  ArmSlot* s = slot(a.device.station, a.device.side);
  faultsOf(*s, a.device.kind).setDeviceFault(a.kind, now, e.end_at);
}

void Bench::startUserStop(const scenario::ArmRef& arm, bool pressed) noexcept {
  // buildEvents accepted this action only for arms whose user stop a program can press.
  forArms(arm, [pressed](ArmSlot& s) { (void)s.arm->pressUserStop(pressed); });
}

void Bench::startCollisionThresholds(const scenario::CollisionThresholdsAction& a) {
  forArms(a.arm, [&](ArmSlot& s) {
    controllers::CollisionThresholds& t = s.thresholds;
    if (a.force) std::copy(a.force->begin(), a.force->end(), t.upper_force.begin());
    if (a.torque) std::copy(a.torque->begin(), a.torque->end(), t.upper_torque.begin());
    if (a.force_contact) {
      std::copy(a.force_contact->begin(), a.force_contact->end(), t.lower_force.begin());
    }
    if (a.torque_contact) {
      std::copy(a.torque_contact->begin(), a.torque_contact->end(), t.lower_torque.begin());
    }
    for (std::size_t j = 0; j < 6; ++j)
      t.lower_force[j] = std::min(t.lower_force[j], t.upper_force[j]);
    for (std::size_t j = 0; j < 7; ++j)
      t.lower_torque[j] = std::min(t.lower_torque[j], t.upper_torque[j]);
    s.pending_thresholds = t;  // applyDeviceSettings, after this cycle
  });
}

void Bench::startControllerStall(const EventState& e, const scenario::ControllerStallAction& a) {
  slot(a.loop.station, a.loop.side)->stalled_until.store(e.end_at, std::memory_order_relaxed);
}

// --- while in force --------------------------------------------------------------------------

void Bench::pushStep(const EventState& e, const scenario::PushAction& a) {
  sim::World& w = *e.body.world;
  const Isometry3d X = w.pose(e.body.id);
  w.applyExternalForce(e.body.id, Vector3d(a.force[0], a.force[1], a.force[2]), X.translation());
  w.applyExternalTorque(e.body.id, Vector3d(a.torque[0], a.torque[1], a.torque[2]));
}

void Bench::moveStep(EventState& e, const scenario::MoveAction& a, TimeNs now) {
  Isometry3d X_goal = e.X_start;
  X_goal.translation() = Vector3d(a.xyz[0], a.xyz[1], a.xyz[2]);
  if (a.rpy) X_goal.linear() = fromRpy(*a.rpy);
  const double fired_s =
      (threaded_ ? w_times_ : event_times_).fired[static_cast<std::size_t>(&e - events_.data())];
  const double total = static_cast<double>(e.end_at - toNs(fired_s));
  const double done = static_cast<double>(now + kCycleNs) - fired_s * 1e9;
  const double s = total > 0.0 ? std::clamp(done / total, 0.0, 1.0) : 1.0;
  if (now >= e.end_at + kCycleNs) return;  // arrived: leave it there
  try {
    e.body.world->setObjectPose(e.body.id, controllers::interpolate(e.X_start, X_goal, s));
  } catch (...) {}
}

void Bench::endLinkChange(EventState& e) {
  // A timed link change ends: back to the scenario's link.
  e.restore_pending = false;
  const auto& a = std::get<scenario::LinkChangeAction>(e.event->action);
  for (Side side : scenario::kSides) {
    if (a.direction != scenario::LinkDirection::kDown)
      up_[idx(side)]->setParams(up_params_[idx(side)]);
    if (a.direction != scenario::LinkDirection::kUp)
      down_[idx(side)]->setParams(down_params_[idx(side)]);
  }
  if (role_) syncStationImpairment();
}

}  // namespace hil::engine
