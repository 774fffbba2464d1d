// The criteria of SCENARIOS.md, evaluated online: each sees one Observation per 1 ms cycle and
// keeps only what its verdict needs (a maximum, a first time), so memory does not grow with the
// length of a run. At the end each reports expected vs actual and the moment that decided it.
//
// What each one measures (scenarios/README.md carries the same for users):
//   reflex / no_reflex  the arm's robot mode is kReflex (FCI's reflex: a collision, a
//                       communication constraints violation, a limit)
//   recovered           after the first reflex at or after the event, the arm is back in
//                       teleoperation: avatar controller mode kTeleop (recovered, faded in),
//                       for an operator arm robot mode kMove
//   tracking            avatar palm vs the palm command it has received (the operator's X_RH_d,
//                       mapped into the avatar station frame): position error, rotation angle
//   holds_pose          palm displacement from where it was when the window opened
//   (windows: [t0, t1] as written, both ends included; an event's window is [fired, end))
//   feedback            force part of the avatar wrench the operator controller renders (tau_h),
//                       times the feedback gain, while the avatar data is fresh and valid
//   brake               the glove's finger brakes as the glove reports them
//   within_limits       every cycle: q in [q_min, q_max], |dq| <= dq_max, commanded |tau_d| <= tau_max,
//                       |d tau_d / dt| <= 1000 Nm/s on what the arm received, and no limit-type
//                       error flag (FCI's own checks)
//   grasp               the object stays within 20 mm of where it sat in the palm frame when the
//                       window opened (no slip), and it was within 0.15 m of the palm then
//   object_pose         the object's centre at time `at`
//   signal              every value of the component in the window within [min, max]
//   lead                the shift that best aligns signal with reference (least squares over
//                       whole cycles, fitLead below) and the RMS error at that shift
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "controllers/arm_model.hpp"
#include "controllers/device_types.hpp"
#include "controllers/types.hpp"
#include "hil/engine/result.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/scenario/scenario.hpp"

namespace hil::engine {

using controllers::Isometry3d;

/// Arms by index: station * 2 + side (operator left, operator right, avatar left, avatar right).
[[nodiscard]] constexpr std::size_t armIndex(scenario::Station station,
                                             scenario::Side side) noexcept {
  return static_cast<std::size_t>(station) * 2 + static_cast<std::size_t>(side);
}
[[nodiscard]] std::string armName(std::size_t index);

/// One arm, one cycle.
struct ArmObservation {
  bool present{false};
  bool state_valid{false};  ///< the arm could be read this cycle
  controllers::RobotMode mode{controllers::RobotMode::kOther};
  bool teleop{false};  ///< avatar: controller kTeleop; operator: robot mode kMove
  Isometry3d X_SH{Isometry3d::Identity()};    ///< palm in its station frame
  bool has_goal{false};                       ///< avatar: a palm command has been received
  Isometry3d X_SH_d{Isometry3d::Identity()};  ///< that command, in the station frame
  controllers::ArmState state;
  controllers::JointLimits limits;
  std::array<double, 7> tau_d{};  ///< torque the arm received this cycle (without gravity)
  bool wrote{false};              ///< a command reached the arm this cycle
  /// Real-time runs, self-clocked arms: observations sample the arm's own loop, so its torque
  /// rate is measured there, every device cycle; this is the largest so far [Nm/s].
  bool rate_by_loop{false};
  std::array<double, 7> max_torque_rate{};
};

/// When each event fired (NaN: not yet) and when its window ends (NaN: open to the end).
struct EventTimes {
  std::vector<std::string> ids;
  std::vector<double> fired;
  std::vector<double> ends;
  [[nodiscard]] int find(const std::string& id) const;
};

struct Observation {
  double t{0.0};  ///< [s]
  std::array<ArmObservation, 4> arms;
  std::array<double, 2> rendered_force{};  ///< [N] per side (operator)
  std::array<std::array<bool, 5>, 2> brake_engaged{};
  std::array<bool, 2> glove_present{};
  std::vector<Isometry3d> objects_W;  ///< by object index (Resolver)
  /// Whether each device of each arm slot answered this cycle as its station judges it (read
  /// ok and, for sampled devices, fresh): [arm index][arm, ft, hand, glove].
  std::array<std::array<bool, 4>, 4> device_ok{};
  std::array<Isometry3d, 2> avatar_palm_W;  ///< avatar palms in the world, by side
  const SignalBus* bus{nullptr};
  const EventTimes* events{nullptr};
};

/// Names a criterion needs resolved against the running bench (objects, signals).
class Resolver {
 public:
  virtual ~Resolver() = default;
  /// Index into Observation::objects_W. @throws std::runtime_error if unknown.
  virtual std::size_t object(const std::string& name) = 0;
  [[nodiscard]] virtual SignalId signal(const std::string& name) const = 0;
  [[nodiscard]] virtual bool armPresent(std::size_t index) const = 0;
};

class CriterionEvaluator {
 public:
  virtual ~CriterionEvaluator() = default;
  /// Real-time. One cycle.
  virtual void observe(const Observation& o) noexcept = 0;
  /// Not real-time. The verdict after the last observation (`completed`: the run reached its
  /// end; a window that did not close yet then fails as "not reached").
  [[nodiscard]] virtual CriterionResult finish(const Observation& last, bool completed) = 0;
};

/// The best alignment of two equally sampled signals: shift k (samples) minimising
/// rms(k) = sqrt(mean_i (s[i] - r[i + m + k])^2) over k in [-m, m], where r holds
/// s.size() + 2 m samples and r[i + m] was taken at the time of s[i]. k > 0: s runs k samples
/// ahead of r (s(t) = r(t + k dt)). Among shifts whose rms is equal (to 1e-12 relative), the
/// one nearest 0 wins, so two flat signals have lead 0.
struct LeadFit {
  long shift{0};            ///< [samples]
  double rms{0.0};          ///< rms(shift)
  double rms_at_zero{0.0};  ///< rms(0): the error without the shift
};
/// Not real-time. @pre r.size() == s.size() + 2 m, s not empty.
[[nodiscard]] LeadFit fitLead(std::span<const double> s, std::span<const double> r, std::size_t m);

/// Not real-time. `events` must outlive the evaluator (the engine owns both for the run).
/// @throws std::runtime_error for a name the bench cannot resolve.
[[nodiscard]] std::unique_ptr<CriterionEvaluator> makeEvaluator(const scenario::Criterion& c,
                                                                const scenario::Scenario& s,
                                                                const EventTimes& events,
                                                                Resolver& resolver);

}  // namespace hil::engine
