#include "hil/engine/criteria.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

namespace hil::engine {
namespace {

using scenario::ArmRef;
using scenario::Window;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
// A cycle is 1 ms: comparisons of times allow half of it for rounding.
constexpr double kHalfCycle = 0.5e-3;

std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* format, ...) {
  char buf[256];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof buf, format, args);
  va_end(args);
  return buf;
}

bool isLimitError(const controllers::ArmErrors& e) {
  using E = controllers::ArmError;
  // Limits only: joint_reflex and cartesian_reflex are collisions (what `reflex` is about).
  for (E flag : {E::joint_position_limits_violation, E::joint_velocity_violation,
                 E::cartesian_position_limits_violation, E::cartesian_velocity_violation,
                 E::controller_torque_discontinuity, E::tau_j_range_violation,
                 E::joint_motion_generator_velocity_limits_violation,
                 E::max_goal_pose_deviation_violation}) {
    if (e.test(flag)) return true;
  }
  return false;
}

/// The time window of a criterion, resolved against the events.
class WindowEval {
 public:
  WindowEval() = default;
  WindowEval(const Window& w, const EventTimes& events, double duration)
      : w_(w), duration_(duration) {
    if (w.kind == Window::Kind::kEvent) event_ = events.find(w.event);
  }
  [[nodiscard]] double start(const Observation& o) const noexcept {
    switch (w_.kind) {
      case Window::Kind::kWholeRun: return 0.0;
      case Window::Kind::kTimes: return w_.t0;
      case Window::Kind::kEvent:
        return event_ >= 0 ? o.events->fired[static_cast<std::size_t>(event_)] : kNaN;
    }
    return kNaN;
  }
  [[nodiscard]] double end(const Observation& o) const noexcept {
    switch (w_.kind) {
      case Window::Kind::kWholeRun: return duration_;
      case Window::Kind::kTimes: return w_.t1;
      case Window::Kind::kEvent: {
        if (event_ < 0) return kNaN;
        const double e = o.events->ends[static_cast<std::size_t>(event_)];
        return std::isnan(e) ? duration_ : e;
      }
    }
    return kNaN;
  }
  /// [t0, t1] for times as written; [fired, end) for an event, whose action is over at its end.
  [[nodiscard]] bool contains(const Observation& o) const noexcept {
    const double a = start(o), b = end(o);
    if (std::isnan(a) || o.t < a - kHalfCycle) return false;
    return w_.kind == Window::Kind::kEvent ? o.t < b - kHalfCycle : o.t <= b + kHalfCycle;
  }
  /// The window opened at all by the end of the run.
  [[nodiscard]] bool opened(const Observation& last) const noexcept {
    const double a = start(last);
    return !std::isnan(a) && a <= last.t + kHalfCycle;
  }
  [[nodiscard]] bool closedBy(const Observation& last) const noexcept {
    const double b = end(last);
    return !std::isnan(b) && b <= last.t + 1e-3 + kHalfCycle;
  }
  [[nodiscard]] std::string describe(const Observation& o) const {
    switch (w_.kind) {
      case Window::Kind::kWholeRun: return "the whole run";
      case Window::Kind::kTimes: return fmt("[%.3f, %.3f] s", w_.t0, w_.t1);
      case Window::Kind::kEvent: {
        const double a = start(o);
        if (std::isnan(a)) return "'" + w_.event + "' (never fired)";
        return fmt("'%s' [%.3f, %.3f] s", w_.event.c_str(), a, end(o));
      }
    }
    return "";
  }
  [[nodiscard]] bool isWholeRun() const noexcept { return w_.kind == Window::Kind::kWholeRun; }

 private:
  Window w_;
  int event_{-1};
  double duration_{0.0};
};

std::vector<std::size_t> armsOf(const ArmRef& ref, const Resolver& r) {
  std::vector<std::size_t> arms;
  if (ref.all) {
    for (std::size_t i = 0; i < 4; ++i) {
      if (r.armPresent(i)) arms.push_back(i);
    }
  } else {
    arms.push_back(armIndex(ref.station, ref.side));
  }
  return arms;
}

std::string armsName(const ArmRef& ref) {
  return ref.all ? std::string("all arms") : armName(armIndex(ref.station, ref.side));
}

class Base : public CriterionEvaluator {
 public:
  Base(const scenario::Criterion& c, const EventTimes& events) : events_(events) {
    result_.id = c.id;
    result_.type = scenario::criterionTypeName(c.spec);
    result_.description = c.description;
    result_.line = c.where.line;
    result_.column = c.where.column;
  }

 protected:
  /// Index of an event criteria refer to with `after` (the parser checked it exists).
  int eventIndex(const std::string& id) const { return events_.find(id); }
  double firedAt(const Observation& o, int event) const noexcept {
    return event >= 0 ? o.events->fired[static_cast<std::size_t>(event)] : kNaN;
  }
  CriterionResult verdict(bool passed, std::string expected, std::string actual,
                          std::optional<double> t = std::nullopt) {
    CriterionResult r = result_;
    r.passed = passed;
    r.expected = std::move(expected);
    r.actual = std::move(actual);
    r.t = t;
    r.figures = figures_;
    return r;
  }
  void figure(std::string name, double value, std::string unit) {
    figures_.push_back({std::move(name), value, std::move(unit)});
  }

  const EventTimes& events_;
  CriterionResult result_;
  std::vector<Figure> figures_;
};

// --- reflex / no_reflex / recovered ------------------------------------------------------------

class ReflexEval final : public Base {
 public:
  ReflexEval(const scenario::Criterion& c, const scenario::ReflexCriterion& s, const EventTimes& e,
             const Resolver& r)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), event_(eventIndex(s.after)) {}
  void observe(const Observation& o) noexcept override {
    const double t0 = firedAt(o, event_);
    if (std::isnan(t0) || o.t < t0 - kHalfCycle || !std::isnan(t_reflex_)) return;
    for (std::size_t a : arms_) {
      if (o.arms[a].mode == controllers::RobotMode::kReflex) t_reflex_ = o.t;
    }
    t_event_ = t0;
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        fmt("%s in a reflex within %.3f s after '%s'", armsName(spec_.arm).c_str(), spec_.within,
            spec_.after.c_str());
    const double t0 = firedAt(last, event_);
    if (std::isnan(t0)) return verdict(false, expected, "'" + spec_.after + "' never fired");
    if (std::isnan(t_reflex_)) {
      return verdict(false, expected, fmt("no reflex by the end (t = %.3f s)", last.t));
    }
    const double dt = t_reflex_ - t0;
    figure("reflex_delay", dt, "s");
    return verdict(dt <= spec_.within + kHalfCycle, expected,
                   fmt("reflex %.3f s after the event", dt), t_reflex_);
  }

 private:
  scenario::ReflexCriterion spec_;
  std::vector<std::size_t> arms_;
  int event_;
  double t_event_{kNaN};
  double t_reflex_{kNaN};
};

class NoReflexEval final : public Base {
 public:
  NoReflexEval(const scenario::Criterion& c, const scenario::NoReflexCriterion& s,
               const EventTimes& e, const Resolver& r, double duration)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), window_(s.during, e, duration) {}
  void observe(const Observation& o) noexcept override {
    if (!std::isnan(t_first_) || !window_.contains(o)) return;
    for (std::size_t a : arms_) {
      if (o.arms[a].mode == controllers::RobotMode::kReflex) {
        t_first_ = o.t;
        arm_ = a;
        errors_ = o.arms[a].state_valid ? o.arms[a].state.current_errors : controllers::ArmErrors{};
        return;
      }
    }
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        "no reflex of " + armsName(spec_.arm) + " during " + window_.describe(last);
    if (!std::isnan(t_first_)) {
      // The arm's own errors say which reflex it was (e.g. joint_position_limits_violation).
      std::string why;
      for (std::size_t i = 0; i < controllers::kArmErrorCount; ++i) {
        const auto e = static_cast<controllers::ArmError>(i);
        if (errors_.test(e)) why += (why.empty() ? "" : ", ") + std::string(toString(e));
      }
      return verdict(false, expected,
                     "reflex of " + armName(arm_) + (why.empty() ? "" : " (" + why + ")"),
                     t_first_);
    }
    if (!window_.isWholeRun() && !window_.opened(last)) {
      return verdict(false, expected, "the window never opened");
    }
    return verdict(true, expected, "no reflex");
  }

 private:
  scenario::NoReflexCriterion spec_;
  std::vector<std::size_t> arms_;
  WindowEval window_;
  double t_first_{kNaN};
  std::size_t arm_{0};
  controllers::ArmErrors errors_;
};

class RecoveredEval final : public Base {
 public:
  RecoveredEval(const scenario::Criterion& c, const scenario::RecoveredCriterion& s,
                const EventTimes& e, const Resolver& r)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), event_(eventIndex(s.after)) {}
  void observe(const Observation& o) noexcept override {
    const double t0 = firedAt(o, event_);
    if (std::isnan(t0) || o.t < t0 - kHalfCycle || !std::isnan(t_back_)) return;
    bool any_reflex = false, all_teleop = true;
    for (std::size_t a : arms_) {
      any_reflex = any_reflex || o.arms[a].mode == controllers::RobotMode::kReflex;
      all_teleop = all_teleop && o.arms[a].teleop;
    }
    if (std::isnan(t_reflex_)) {
      if (any_reflex) t_reflex_ = o.t;
      return;
    }
    if (all_teleop) t_back_ = o.t;
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        fmt("%s back in teleoperation within %.3f s after '%s'", armsName(spec_.arm).c_str(),
            spec_.within, spec_.after.c_str());
    const double t0 = firedAt(last, event_);
    if (std::isnan(t0)) return verdict(false, expected, "'" + spec_.after + "' never fired");
    if (std::isnan(t_reflex_))
      return verdict(false, expected, "there was no reflex to recover from");
    if (std::isnan(t_back_)) {
      return verdict(
          false, expected,
          fmt("not back by the end (reflex at %.3f s, run ended at %.3f s)", t_reflex_, last.t));
    }
    const double dt = t_back_ - t0;
    figure("recovery_time", dt, "s");
    return verdict(dt <= spec_.within + kHalfCycle, expected,
                   fmt("back %.3f s after the event (reflex at %.3f s)", dt, t_reflex_), t_back_);
  }

 private:
  scenario::RecoveredCriterion spec_;
  std::vector<std::size_t> arms_;
  int event_;
  double t_reflex_{kNaN};
  double t_back_{kNaN};
};

// --- tracking / holds_pose ---------------------------------------------------------------------

class TrackingEval final : public Base {
 public:
  TrackingEval(const scenario::Criterion& c, const scenario::TrackingCriterion& s,
               const EventTimes& e, const Resolver& r, double duration)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), window_(s.during, e, duration) {}
  void observe(const Observation& o) noexcept override {
    if (!window_.contains(o)) return;
    for (std::size_t a : arms_) {
      const ArmObservation& arm = o.arms[a];
      ++samples_;
      if (!arm.has_goal || !arm.state_valid) {
        ++missing_;
        continue;
      }
      const double e = (arm.X_SH.translation() - arm.X_SH_d.translation()).norm();
      const double angle =
          Eigen::AngleAxisd(arm.X_SH.linear() * arm.X_SH_d.linear().transpose()).angle();
      sum_sq_ += e * e;
      ++counted_;
      if (e > max_error_) max_error_ = e, t_max_error_ = o.t;
      if (angle > max_angle_) max_angle_ = angle, t_max_angle_ = o.t;
    }
  }
  CriterionResult finish(const Observation& last, bool) override {
    std::string expected =
        fmt("%s palm within %.4f m", armsName(spec_.arm).c_str(), spec_.max_error);
    if (spec_.max_angle) expected += fmt(" and %.4f rad", *spec_.max_angle);
    expected += " of its command during " + window_.describe(last);
    if (counted_ == 0) return verdict(false, expected, "no palm command was tracked in the window");
    figure("max_error", max_error_, "m");
    figure("rms_error", std::sqrt(sum_sq_ / static_cast<double>(counted_)), "m");
    figure("max_angle", max_angle_, "rad");
    std::string actual = fmt("max %.4f m", max_error_);
    if (spec_.max_angle) actual += fmt(", %.4f rad", max_angle_);
    if (missing_ > 0) actual += fmt(" (%zu cycles without a command)", missing_);
    const bool position_ok = max_error_ <= spec_.max_error;
    const bool angle_ok = !spec_.max_angle || max_angle_ <= *spec_.max_angle;
    const double t_bad = !position_ok ? t_max_error_ : t_max_angle_;
    return verdict(position_ok && angle_ok && missing_ == 0, expected, actual,
                   position_ok && angle_ok ? std::optional<double>() : t_bad);
  }

 private:
  scenario::TrackingCriterion spec_;
  std::vector<std::size_t> arms_;
  WindowEval window_;
  std::size_t samples_{0}, missing_{0}, counted_{0};
  double sum_sq_{0.0}, max_error_{0.0}, max_angle_{0.0};
  double t_max_error_{0.0}, t_max_angle_{0.0};
};

class HoldsPoseEval final : public Base {
 public:
  HoldsPoseEval(const scenario::Criterion& c, const scenario::HoldsPoseCriterion& s,
                const EventTimes& e, const Resolver& r, double duration)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), window_(s.during, e, duration) {}
  void observe(const Observation& o) noexcept override {
    if (!window_.contains(o)) return;
    for (std::size_t k = 0; k < arms_.size() && k < start_.size(); ++k) {
      const ArmObservation& arm = o.arms[arms_[k]];
      if (!arm.state_valid) continue;
      if (!started_[k]) {
        start_[k] = arm.X_SH.translation();
        started_[k] = true;
        continue;
      }
      const double d = (arm.X_SH.translation() - start_[k]).norm();
      if (d > max_drift_) max_drift_ = d, t_max_ = o.t;
    }
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        fmt("%s palm within %.4f m of where it was during %s", armsName(spec_.arm).c_str(),
            spec_.max_drift, window_.describe(last).c_str());
    if (!started_[0]) return verdict(false, expected, "the window never opened");
    figure("max_drift", max_drift_, "m");
    const bool ok = max_drift_ <= spec_.max_drift;
    return verdict(ok, expected, fmt("drifted up to %.4f m", max_drift_),
                   ok ? std::optional<double>() : t_max_);
  }

 private:
  scenario::HoldsPoseCriterion spec_;
  std::vector<std::size_t> arms_;
  WindowEval window_;
  std::array<controllers::Vector3d, 4> start_{};
  std::array<bool, 4> started_{};
  double max_drift_{0.0}, t_max_{0.0};
};

// --- feedback / brake --------------------------------------------------------------------------

class FeedbackEval final : public Base {
 public:
  FeedbackEval(const scenario::Criterion& c, const scenario::FeedbackCriterion& s,
               const EventTimes& e)
      : Base(c, e), spec_(s), event_(eventIndex(s.after)) {}
  void observe(const Observation& o) noexcept override {
    const double t0 = firedAt(o, event_);
    if (std::isnan(t0) || o.t < t0 - kHalfCycle || o.t > t0 + spec_.within + kHalfCycle) return;
    const double f = o.rendered_force[static_cast<std::size_t>(spec_.side)];
    if (f > peak_) peak_ = f, t_peak_ = o.t;
    if (std::isnan(t_reached_) && f >= spec_.min_force) t_reached_ = o.t;
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        fmt("operator %s hand pushed with >= %.2f N within %.3f s after '%s'",
            scenario::toString(spec_.side), spec_.min_force, spec_.within, spec_.after.c_str());
    const double t0 = firedAt(last, event_);
    if (std::isnan(t0)) return verdict(false, expected, "'" + spec_.after + "' never fired");
    figure("peak_force", peak_, "N");
    if (std::isnan(t_reached_)) {
      return verdict(false, expected, fmt("at most %.2f N in that time", peak_), t_peak_);
    }
    figure("delay", t_reached_ - t0, "s");
    return verdict(true, expected,
                   fmt("%.2f N reached %.3f s after the event (peak %.2f N)", spec_.min_force,
                       t_reached_ - t0, peak_),
                   t_reached_);
  }

 private:
  scenario::FeedbackCriterion spec_;
  int event_;
  double peak_{0.0}, t_peak_{0.0}, t_reached_{kNaN};
};

class BrakeEval final : public Base {
 public:
  BrakeEval(const scenario::Criterion& c, const scenario::BrakeCriterion& s, const EventTimes& e)
      : Base(c, e), spec_(s), event_(eventIndex(s.after)) {}
  void observe(const Observation& o) noexcept override {
    const double t0 = firedAt(o, event_);
    if (std::isnan(t0) || o.t < t0 - kHalfCycle || !std::isnan(t_switched_)) return;
    const auto& b = o.brake_engaged[static_cast<std::size_t>(spec_.side)];
    bool match = true;
    for (std::size_t f = 0; f < 5; ++f) {
      if (spec_.finger && *spec_.finger != f) continue;
      match = match && b[f] == spec_.engaged;
    }
    if (match) t_switched_ = o.t;
  }
  CriterionResult finish(const Observation& last, bool) override {
    static constexpr const char* kNames[] = {"thumb", "index", "middle", "ring", "pinky"};
    const std::string which =
        spec_.finger ? std::string(kNames[*spec_.finger]) + " brake" : std::string("every brake");
    const std::string expected = fmt(
        "%s glove: %s %s within %.3f s after '%s'", scenario::toString(spec_.side), which.c_str(),
        spec_.engaged ? "engaged" : "released", spec_.within, spec_.after.c_str());
    const double t0 = firedAt(last, event_);
    if (std::isnan(t0)) return verdict(false, expected, "'" + spec_.after + "' never fired");
    if (std::isnan(t_switched_)) return verdict(false, expected, "it never switched");
    const double dt = t_switched_ - t0;
    figure("delay", dt, "s");
    return verdict(dt <= spec_.within + kHalfCycle, expected,
                   fmt("switched %.3f s after the event", dt), t_switched_);
  }

 private:
  scenario::BrakeCriterion spec_;
  int event_;
  double t_switched_{kNaN};
};

// --- within_limits -----------------------------------------------------------------------------

class WithinLimitsEval final : public Base {
 public:
  WithinLimitsEval(const scenario::Criterion& c, const scenario::WithinLimitsCriterion& s,
                   const EventTimes& e, const Resolver& r, double duration)
      : Base(c, e), spec_(s), arms_(armsOf(s.arm, r)), window_(s.during, e, duration) {}
  void observe(const Observation& o) noexcept override {
    if (!window_.contains(o)) return;
    for (std::size_t k = 0; k < arms_.size() && k < 4; ++k) {
      const ArmObservation& arm = o.arms[arms_[k]];
      if (!arm.state_valid) continue;
      const controllers::ArmState& s = arm.state;
      const controllers::JointLimits& L = arm.limits;
      for (int j = 0; j < 7; ++j) {
        const auto u = static_cast<std::size_t>(j);
        worst(o, arms_[k], j, "position", std::max(L.q_min[j] - s.q[u], s.q[u] - L.q_max[j]),
              "rad");
        worst(o, arms_[k], j, "velocity", std::abs(s.dq[u]) - L.dq_max[j], "rad/s");
        // The commanded torque: what a controller can get wrong. The measured tau_J may pass
        // tau_max when the brakes catch a reflex; FCI checks its range itself (error flags).
        if (arm.wrote) {
          worst(o, arms_[k], j, "commanded torque", std::abs(arm.tau_d[u]) - L.tau_max[j], "Nm");
        }
        if (arm.rate_by_loop) {
          worst(o, arms_[k], j, "torque rate", arm.max_torque_rate[u] - 1000.0, "Nm/s");
        } else if (arm.wrote && had_last_[k]) {
          worst(o, arms_[k], j, "torque rate",
                std::abs(arm.tau_d[u] - tau_last_[k][u]) / 1e-3 - 1000.0, "Nm/s");
        }
      }
      if (arm.wrote) {
        tau_last_[k] = arm.tau_d;
        had_last_[k] = true;
      } else {
        had_last_[k] = false;
      }
      if (std::isnan(t_flag_) &&
          (isLimitError(s.current_errors) || isLimitError(s.last_motion_errors))) {
        t_flag_ = o.t;
        flag_arm_ = arms_[k];
      }
    }
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected = "no joint position, velocity, torque or torque-rate limit of " +
                                 armsName(spec_.arm) + " crossed during " + window_.describe(last);
    if (!std::isnan(t_flag_)) {
      return verdict(false, expected, armName(flag_arm_) + " reported a limit violation", t_flag_);
    }
    if (excess_ > 0.0) {
      return verdict(false, expected,
                     fmt("%s joint %d %s exceeded its limit by %.4g %s", armName(arm_).c_str(),
                         joint_ + 1, what_, excess_, unit_),
                     t_excess_);
    }
    return verdict(true, expected, "none crossed");
  }

 private:
  void worst(const Observation& o, std::size_t arm, int joint, const char* what, double excess,
             const char* unit) noexcept {
    if (excess > excess_) {
      excess_ = excess, t_excess_ = o.t, arm_ = arm, joint_ = joint, what_ = what, unit_ = unit;
    }
  }
  scenario::WithinLimitsCriterion spec_;
  std::vector<std::size_t> arms_;
  WindowEval window_;
  std::array<std::array<double, 7>, 4> tau_last_{};
  std::array<bool, 4> had_last_{};
  double excess_{0.0}, t_excess_{0.0};
  std::size_t arm_{0};
  int joint_{0};
  const char* what_{""};
  const char* unit_{""};
  double t_flag_{kNaN};
  std::size_t flag_arm_{0};
};

// --- grasp / object_pose -----------------------------------------------------------------------

class GraspEval final : public Base {
 public:
  static constexpr double kMaxSlip = 0.02;   // [m]
  static constexpr double kMaxReach = 0.15;  // [m]
  GraspEval(const scenario::Criterion& c, const scenario::GraspCriterion& s, const EventTimes& e,
            Resolver& r, double duration)
      : Base(c, e), spec_(s), object_(r.object(s.object)), window_(s.during, e, duration) {}
  void observe(const Observation& o) noexcept override {
    if (!window_.contains(o)) return;
    const Isometry3d& X_WP = o.avatar_palm_W[static_cast<std::size_t>(spec_.hand)];
    const controllers::Vector3d p_PO = X_WP.inverse() * o.objects_W[object_].translation();
    if (!started_) {
      started_ = true;
      p_PO_start_ = p_PO;
      reach_ = p_PO.norm();
      return;
    }
    const double slip = (p_PO - p_PO_start_).norm();
    if (slip > slip_) slip_ = slip, t_slip_ = o.t;
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string expected =
        fmt("'%s' held by the avatar %s hand (within %.3f m of the palm, slip <= %.3f m) during %s",
            spec_.object.c_str(), scenario::toString(spec_.hand), kMaxReach, kMaxSlip,
            window_.describe(last).c_str());
    if (!started_) return verdict(false, expected, "the window never opened");
    figure("distance_to_palm", reach_, "m");
    figure("slip", slip_, "m");
    if (reach_ > kMaxReach) {
      return verdict(false, expected, fmt("the object was %.3f m from the palm", reach_));
    }
    const bool ok = slip_ <= kMaxSlip;
    return verdict(ok, expected, fmt("slipped %.4f m", slip_),
                   ok ? std::optional<double>() : t_slip_);
  }

 private:
  scenario::GraspCriterion spec_;
  std::size_t object_;
  WindowEval window_;
  bool started_{false};
  controllers::Vector3d p_PO_start_{controllers::Vector3d::Zero()};
  double reach_{0.0}, slip_{0.0}, t_slip_{0.0};
};

class ObjectPoseEval final : public Base {
 public:
  ObjectPoseEval(const scenario::Criterion& c, const scenario::ObjectPoseCriterion& s,
                 const EventTimes& e, Resolver& r)
      : Base(c, e), spec_(s), object_(r.object(s.object)) {}
  void observe(const Observation& o) noexcept override {
    if (seen_ || o.t < spec_.at - kHalfCycle) return;
    seen_ = true;
    p_ = o.objects_W[object_].translation();
  }
  CriterionResult finish(const Observation&, bool) override {
    const std::string expected =
        fmt("'%s' within %.4f m of (%.3f, %.3f, %.3f) at %.3f s", spec_.object.c_str(),
            spec_.tolerance, spec_.xyz[0], spec_.xyz[1], spec_.xyz[2], spec_.at);
    if (!seen_) return verdict(false, expected, "the run ended before that time");
    const double d = (p_ - controllers::Vector3d(spec_.xyz[0], spec_.xyz[1], spec_.xyz[2])).norm();
    figure("distance", d, "m");
    return verdict(d <= spec_.tolerance, expected,
                   fmt("at (%.3f, %.3f, %.3f), %.4f m away", p_.x(), p_.y(), p_.z(), d), spec_.at);
  }

 private:
  scenario::ObjectPoseCriterion spec_;
  std::size_t object_;
  bool seen_{false};
  controllers::Vector3d p_{controllers::Vector3d::Zero()};
};

// --- signal ------------------------------------------------------------------------------------

class SignalEval final : public Base {
 public:
  SignalEval(const scenario::Criterion& c, const scenario::SignalCriterion& s, const EventTimes& e,
             const Resolver& r, double duration)
      : Base(c, e), spec_(s), signal_(r.signal(s.signal)), window_(s.during, e, duration) {
    if (!signal_.valid()) {
      throw std::runtime_error("criterion '" + c.id + "': this run does not record '" + s.signal +
                               "' (see hil signals)");
    }
  }
  void observe(const Observation& o) noexcept override {
    if (!window_.contains(o)) return;
    const double v = o.bus->component(signal_, spec_.component);
    ++samples_;
    if (std::isnan(v)) {
      if (std::isnan(t_nan_)) t_nan_ = o.t;
      return;
    }
    if (v < lo_) lo_ = v, t_lo_ = o.t;
    if (v > hi_) hi_ = v, t_hi_ = o.t;
  }
  CriterionResult finish(const Observation& last, bool) override {
    std::string bounds;
    if (spec_.min && spec_.max)
      bounds = fmt("in [%.4g, %.4g]", *spec_.min, *spec_.max);
    else if (spec_.min)
      bounds = fmt(">= %.4g", *spec_.min);
    else if (spec_.max)
      bounds = fmt("<= %.4g", *spec_.max);
    if (spec_.reaches)
      bounds += (bounds.empty() ? "" : " and ") + fmt("reaching %.4g", *spec_.reaches);
    const std::string unit = last.bus->info(signal_).unit;
    const std::string expected = spec_.signal + componentName() + " " + bounds + " " + unit +
                                 " during " + window_.describe(last);
    if (samples_ == 0) return verdict(false, expected, "the window never opened");
    if (!std::isnan(t_nan_)) return verdict(false, expected, "no value (NaN)", t_nan_);
    figure("min", lo_, unit);
    figure("max", hi_, unit);
    const std::string actual = fmt("range [%.4g, %.4g]", lo_, hi_);
    if (spec_.min && lo_ < *spec_.min) return verdict(false, expected, actual, t_lo_);
    if (spec_.max && hi_ > *spec_.max) return verdict(false, expected, actual, t_hi_);
    if (spec_.reaches && hi_ < *spec_.reaches) {
      return verdict(false, expected, actual + fmt(", peak %.4g", hi_), t_hi_);
    }
    return verdict(true, expected, actual,
                   spec_.reaches ? std::optional<double>(t_hi_) : std::nullopt);
  }

 private:
  std::string componentName() const {
    using Kind = scenario::SignalCondition::Component::Kind;
    if (!spec_.component_given) return "";
    switch (spec_.component.kind) {
      case Kind::kIndex: return fmt("[%zu]", spec_.component.index);
      case Kind::kNorm: return " (norm)";
      case Kind::kMax: return " (max)";
      case Kind::kMin: return " (min)";
    }
    return "";
  }
  scenario::SignalCriterion spec_;
  SignalId signal_;
  WindowEval window_;
  std::size_t samples_{0};
  double lo_{kInf}, hi_{-kInf}, t_lo_{0.0}, t_hi_{0.0}, t_nan_{kNaN};
};

// --- lead --------------------------------------------------------------------------------------

class LeadEval final : public Base {
 public:
  LeadEval(const scenario::Criterion& c, const scenario::LeadCriterion& s, const EventTimes& e,
           const Resolver& r)
      : Base(c, e),
        spec_(s),
        signal_(r.signal(s.signal)),
        reference_(r.signal(s.reference)),
        m_(static_cast<std::size_t>(std::llround(s.search / kCycle))),
        n_(static_cast<std::size_t>(std::llround((s.during.t1 - s.during.t0) / kCycle)) + 1) {
    for (const auto& [id, name] :
         {std::pair{signal_, s.signal}, std::pair{reference_, s.reference}}) {
      if (!id.valid()) {
        throw std::runtime_error("criterion '" + c.id + "': this run does not record '" + name +
                                 "' (see hil signals)");
      }
    }
    // Allocated here, off the loop: observe() only appends within these capacities.
    s_.reserve(n_ + 1);
    r_.reserve(n_ + 2 * m_ + 3);
  }
  void observe(const Observation& o) noexcept override {
    const double t0 = spec_.during.t0, t1 = spec_.during.t1;
    if (o.t >= t0 - spec_.search - kHalfCycle && o.t <= t1 + spec_.search + kHalfCycle &&
        r_.size() < r_.capacity()) {
      const double v = o.bus->component(reference_, spec_.component);
      if (std::isnan(v) && std::isnan(t_nan_)) t_nan_ = o.t, nan_name_ = &spec_.reference;
      if (r_.empty()) r_t0_ = o.t;
      r_.push_back(v);
    }
    if (o.t >= t0 - kHalfCycle && o.t <= t1 + kHalfCycle && s_.size() < s_.capacity()) {
      const double v = o.bus->component(signal_, spec_.component);
      if (std::isnan(v) && std::isnan(t_nan_)) t_nan_ = o.t, nan_name_ = &spec_.signal;
      if (s_.empty()) s_t0_ = o.t;
      s_.push_back(v);
    }
  }
  CriterionResult finish(const Observation& last, bool) override {
    const std::string unit = last.bus->info(signal_).unit;
    std::string expected = fmt("%s leads %s by >= %.3f s", name(spec_.signal).c_str(),
                               name(spec_.reference).c_str(), spec_.min_lead);
    if (spec_.max_lead) expected += fmt(" and <= %.3f s", *spec_.max_lead);
    expected += fmt(" with RMS error <= %.4g %s during [%.3f, %.3f] s (shifts up to +-%.3f s)",
                    spec_.max_error, unit.c_str(), spec_.during.t0, spec_.during.t1, spec_.search);
    if (s_.empty() || r_.empty()) return verdict(false, expected, "the window never opened");
    if (!std::isnan(t_nan_)) {
      return verdict(false, expected, "no value (NaN) of " + *nan_name_, t_nan_);
    }
    // The reference around the window, symmetric: as many cycles before s_'s first sample as
    // after its last (the run's first or last cycle may fall just outside t0 - search or
    // t1 + search; the parser kept the window that far from both ends).
    const long before = std::lround((s_t0_ - r_t0_) / kCycle);
    const long after = static_cast<long>(r_.size()) - before - static_cast<long>(s_.size());
    const long m = std::min({before, after, static_cast<long>(m_)});
    const double largest =
        std::max(std::abs(spec_.min_lead), spec_.max_lead ? std::abs(*spec_.max_lead) : 0.0);
    if (m < 0 || static_cast<double>(m) * kCycle < largest - kHalfCycle) {
      return verdict(false, expected, "the run ended before the window and the search closed");
    }
    const std::span<const double> r(r_.data() + (before - m),
                                    s_.size() + 2 * static_cast<std::size_t>(m));
    const LeadFit fit = fitLead(s_, r, static_cast<std::size_t>(m));
    const double lead = static_cast<double>(fit.shift) * kCycle;
    figure("lead", lead, "s");
    figure("rms_error", fit.rms, unit);
    figure("rms_error_unshifted", fit.rms_at_zero, unit);
    const std::string actual = fmt("leads by %.3f s with RMS error %.4g %s (unshifted: %.4g)", lead,
                                   fit.rms, unit.c_str(), fit.rms_at_zero);
    const bool ok = lead >= spec_.min_lead - kHalfCycle &&
                    (!spec_.max_lead || lead <= *spec_.max_lead + kHalfCycle) &&
                    fit.rms <= spec_.max_error;
    return verdict(ok, expected, actual);
  }

 private:
  static constexpr double kCycle = 1e-3;  // [s] one observation per cycle
  std::string name(const std::string& signal) const {
    using Kind = scenario::SignalCondition::Component::Kind;
    if (!spec_.component_given) return signal;
    switch (spec_.component.kind) {
      case Kind::kIndex: return signal + fmt("[%zu]", spec_.component.index);
      case Kind::kNorm: return signal + " (norm)";
      case Kind::kMax: return signal + " (max)";
      case Kind::kMin: return signal + " (min)";
    }
    return signal;
  }
  scenario::LeadCriterion spec_;
  SignalId signal_, reference_;
  std::size_t m_, n_;
  std::vector<double> s_, r_;
  double s_t0_{0.0}, r_t0_{0.0};  // [s] times of the first samples kept
  double t_nan_{kNaN};
  const std::string* nan_name_{nullptr};
};

}  // namespace

LeadFit fitLead(std::span<const double> s, std::span<const double> r, std::size_t m) {
  const auto rms = [&](long k) {
    double sum = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const double e = s[i] - r[static_cast<std::size_t>(static_cast<long>(i + m) + k)];
      sum += e * e;
    }
    return std::sqrt(sum / static_cast<double>(s.size()));
  };
  LeadFit fit;
  fit.rms_at_zero = rms(0);
  fit.rms = fit.rms_at_zero;
  // Outward from 0 (0, 1, -1, 2, -2, ...): a shift replaces the best only when clearly better.
  for (long d = 1; d <= static_cast<long>(m); ++d) {
    for (const long k : {d, -d}) {
      const double e = rms(k);
      if (e < fit.rms * (1.0 - 1e-12)) fit.rms = e, fit.shift = k;
    }
  }
  return fit;
}

std::string armName(std::size_t index) {
  static constexpr const char* kNames[] = {"operator/left", "operator/right", "avatar/left",
                                           "avatar/right"};
  return index < 4 ? kNames[index] : "?";
}

int EventTimes::find(const std::string& id) const {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] == id) return static_cast<int>(i);
  }
  return -1;
}

std::unique_ptr<CriterionEvaluator> makeEvaluator(const scenario::Criterion& c,
                                                  const scenario::Scenario& s, const EventTimes& e,
                                                  Resolver& r) {
  const double d = s.duration;
  return std::visit(
      [&](const auto& spec) -> std::unique_ptr<CriterionEvaluator> {
        using T = std::decay_t<decltype(spec)>;
        if constexpr (std::is_same_v<T, scenario::ReflexCriterion>) {
          return std::make_unique<ReflexEval>(c, spec, e, r);
        } else if constexpr (std::is_same_v<T, scenario::NoReflexCriterion>) {
          return std::make_unique<NoReflexEval>(c, spec, e, r, d);
        } else if constexpr (std::is_same_v<T, scenario::RecoveredCriterion>) {
          return std::make_unique<RecoveredEval>(c, spec, e, r);
        } else if constexpr (std::is_same_v<T, scenario::TrackingCriterion>) {
          return std::make_unique<TrackingEval>(c, spec, e, r, d);
        } else if constexpr (std::is_same_v<T, scenario::HoldsPoseCriterion>) {
          return std::make_unique<HoldsPoseEval>(c, spec, e, r, d);
        } else if constexpr (std::is_same_v<T, scenario::FeedbackCriterion>) {
          return std::make_unique<FeedbackEval>(c, spec, e);
        } else if constexpr (std::is_same_v<T, scenario::BrakeCriterion>) {
          return std::make_unique<BrakeEval>(c, spec, e);
        } else if constexpr (std::is_same_v<T, scenario::WithinLimitsCriterion>) {
          return std::make_unique<WithinLimitsEval>(c, spec, e, r, d);
        } else if constexpr (std::is_same_v<T, scenario::GraspCriterion>) {
          return std::make_unique<GraspEval>(c, spec, e, r, d);
        } else if constexpr (std::is_same_v<T, scenario::ObjectPoseCriterion>) {
          return std::make_unique<ObjectPoseEval>(c, spec, e, r);
        } else if constexpr (std::is_same_v<T, scenario::LeadCriterion>) {
          return std::make_unique<LeadEval>(c, spec, e, r);
        } else {
          return std::make_unique<SignalEval>(c, spec, e, r, d);
        }
      },
      c.spec);
}

}  // namespace hil::engine
