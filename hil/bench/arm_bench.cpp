#include "hil/bench/arm_bench.hpp"

#include <cstdio>
#include <exception>
#include <ostream>

#include "controllers/pose_math.hpp"
#include "drivers/monotonic_clock.hpp"
#include "hil/util/text.hpp"

namespace hil::bench {

namespace {

using controllers::ArmError;
using controllers::ArmErrors;
using controllers::ArmState;
using controllers::RobotMode;
using controllers::Vector7d;

using util::fixedNumber;

std::string errorNames(const ArmErrors& errors) {
  std::string names;
  for (std::size_t i = 0; i < controllers::kArmErrorCount; ++i) {
    const auto e = static_cast<ArmError>(i);
    if (!errors.test(e)) continue;
    if (!names.empty()) names += ',';
    names += controllers::toString(e);
  }
  return names.empty() ? "none" : names;
}

bool thresholdsWellFormed(const controllers::CollisionThresholds& t) {
  auto ok = [](const auto& lower, const auto& upper) {
    for (std::size_t i = 0; i < lower.size(); ++i) {
      if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || lower[i] < 0.0 ||
          upper[i] < lower[i]) {
        return false;
      }
    }
    return true;
  };
  return ok(t.lower_torque, t.upper_torque) && ok(t.lower_force, t.upper_force);
}

template <std::size_t N>
std::string list(const std::array<double, N>& a, int decimals) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) s += (i ? " " : "") + fixedNumber(a[i], decimals);
  return s;
}

enum class Phase : std::uint8_t { kStream, kMove };

enum class MoveEnd : std::uint8_t {
  kNotRun,
  kCompleted,
  kReflex,         ///< the arm left kMove on its own (reflex, user stop)
  kRefused,        ///< write() refused or faulted
  kVelocityGuard,  ///< some |dq| above the bench's guard
  kTorqueCap,      ///< a command above the bench's torque cap
  kDisconnected,   ///< read() lost the device
};

const char* toString(MoveEnd e) {
  switch (e) {
    case MoveEnd::kNotRun: return "not_run";
    case MoveEnd::kCompleted: return "completed";
    case MoveEnd::kReflex: return "reflex";
    case MoveEnd::kRefused: return "refused";
    case MoveEnd::kVelocityGuard: return "velocity_guard";
    case MoveEnd::kTorqueCap: return "torque_cap";
    case MoveEnd::kDisconnected: return "disconnected";
  }
  return "?";
}

constexpr std::size_t kMoveJoint = 6;
constexpr TimeNs kMoveStartTimeoutNs =
    200'000'000;  // [ns]  // joint 7: the lightest link, the wrist roll

/// The per-cycle part: everything fixed-size, nothing allocated (it runs inside libfranka's
/// callback on the real arm).
class ArmBenchSink final : public drivers::CycleSink {
 public:
  ArmBenchSink(drivers::Arm& arm, const ArmBenchOptions& o, const ArmMoveHook& hook)
      : arm_(arm), o_(o), hook_(hook) {
    for (std::size_t j = 0; j < 7; ++j) {
      tau_cap_[j] = o.move_torque_cap_fraction * kPandaTauMax[j];
    }
  }

  void begin(Phase phase) noexcept {
    phase_ = phase;
    done_ = false;
    phase_started_ = false;
  }
  [[nodiscard]] bool done() const noexcept { return done_; }

  void onCycle(TimeNs now, TimeNs /*dt*/) noexcept override {
    ArmState& s = state_;
    const drivers::Status status = arm_.read(now, s);
    if (!status.ok()) {
      ++not_ok_reads_;
      if (status.code == drivers::StatusCode::kDisconnected) {
        if (phase_ == Phase::kMove) move_end_ = MoveEnd::kDisconnected;
        finish();
        return;
      }
    }
    if (!have_start_) {
      q_start_ = s.q;
      mode_start_ = s.robot_mode;
      errors_start_ = s.current_errors;
      have_start_ = true;
    }
    for (std::size_t j = 0; j < 7; ++j) {
      const JointLimitMargin m =
          jointLimitMargin(s.q[j], kPandaQMin[j], kPandaQMax[j], o_.near_limit_fraction);
      if (m.margin_rad < margin_min_[j]) {
        margin_min_[j] = m.margin_rad;
        margin_worst_[j] = m;
      }
      q_seen_min_[j] = std::min(q_seen_min_[j], s.q[j]);
      q_seen_max_[j] = std::max(q_seen_max_[j], s.q[j]);
    }
    mode_end_ = s.robot_mode;
    errors_end_ = s.current_errors;
    if (phase_ == Phase::kStream) {
      stream(s);
    } else {
      move(now, s);
    }
  }

  // --- results (read after the loop) ---
  StampStatistics stamps{kFciPeriodNs};
  StampStatistics arrivals{kFciPeriodNs};
  std::array<RunningStats, 7> tau_ext_rest{};
  std::uint64_t contact_at_rest_cycles{0};
  std::uint64_t not_ok_reads_{0};
  std::array<double, 7> q_start_{};
  std::array<double, 7> margin_min_{kInf, kInf, kInf, kInf, kInf, kInf, kInf};
  std::array<JointLimitMargin, 7> margin_worst_{};
  std::array<double, 7> q_seen_min_{kInf, kInf, kInf, kInf, kInf, kInf, kInf};
  std::array<double, 7> q_seen_max_{-kInf, -kInf, -kInf, -kInf, -kInf, -kInf, -kInf};
  RobotMode mode_start_{RobotMode::kOther};
  RobotMode mode_end_{RobotMode::kOther};
  ArmErrors errors_start_;
  ArmErrors errors_end_;
  // Move.
  MoveEnd move_end_{MoveEnd::kNotRun};
  const char* move_refusal_{""};  ///< Status::message of a refused write (static text)
  ArmErrors move_errors_;         ///< last_motion_errors when the arm left kMove
  std::uint64_t move_cycles_{0};
  double move_time_s_{0};
  RunningStats tracking_error_rad_;              ///< q_d - q of the moved joint
  RunningStats reached_offset_rad_;              ///< q - q_start of the moved joint
  std::array<double, 7> move_hold_error_max_{};  ///< |q - q_start| of the held joints [rad]
  std::array<double, 7> move_dq_max_{};
  std::array<double, 7> move_tau_d_max_{};
  std::array<double, 7> move_tau_ext_max_{};
  std::array<double, 7> tau_cap_{};

 private:
  void finish() noexcept {
    done_ = true;
    if (arm_.clocking() == drivers::Clocking::kSelf) arm_.stopSelfClocked();
  }

  void stream(const ArmState& s) noexcept {
    if (!phase_started_) {
      phase_started_ = true;
      phase_t0_ = s.time;
    }
    stamps.add(s.time);
    arrivals.add(drivers::monotonicNs());
    for (std::size_t j = 0; j < 7; ++j) tau_ext_rest[j].add(s.tau_ext_hat_filtered[j]);
    bool contact = false;
    for (const bool c : s.joint_contact) contact |= c;
    for (const bool c : s.cartesian_contact) contact |= c;
    contact_at_rest_cycles += contact;
    if (static_cast<double>(s.time - phase_t0_) * 1e-9 >= o_.duration_s) finish();
  }

  void move(TimeNs now, const ArmState& s) noexcept {
    if (!phase_started_) {
      phase_started_ = true;
      phase_t0_ = s.time;
      q_move0_ = s.q;
      tau_last_.setZero();  // a new motion's first command is checked against zero torque
      seen_move_ = false;
    } else {
      // Once the arm has entered kMove, leaving it is the arm's own stop (a reflex, a user
      // stop); kReflex or a user stop before that is one too. FCI may take a few cycles to
      // report kMove after the first command, so idle before it is waited for (a while).
      const RobotMode m = s.robot_mode;
      seen_move_ |= m == RobotMode::kMove;
      const bool stopped = m == RobotMode::kReflex || m == RobotMode::kUserStopped ||
                           m == RobotMode::kOther || (seen_move_ && m != RobotMode::kMove);
      if (stopped || (!seen_move_ && s.time - phase_t0_ > kMoveStartTimeoutNs)) {
        move_end_ = stopped ? MoveEnd::kReflex : MoveEnd::kRefused;
        move_refusal_ = "the arm did not enter kMove within 200 ms of the first command";
        move_errors_ = s.last_motion_errors;
        finish();
        return;
      }
    }
    ++move_cycles_;
    const double t = static_cast<double>(s.time - phase_t0_) * 1e-9;
    move_time_s_ = t;
    if (hook_) hook_(t);
    double offset = 0, velocity = 0;
    o_.swing.sample(t, offset, velocity);
    Vector7d tau_d;
    bool too_fast = false;
    for (std::size_t j = 0; j < 7; ++j) {
      const double q_d = q_move0_[j] + (j == kMoveJoint ? offset : 0.0);
      const double dq_d = j == kMoveJoint ? velocity : 0.0;
      tau_d[static_cast<int>(j)] =
          o_.stiffness[j] * (q_d - s.q[j]) + o_.damping[j] * (dq_d - s.dq[j]);
      too_fast |= std::fabs(s.dq[j]) > o_.move_velocity_guard;
      move_dq_max_[j] = std::max(move_dq_max_[j], std::fabs(s.dq[j]));
      move_tau_ext_max_[j] = std::max(move_tau_ext_max_[j], std::fabs(s.tau_ext_hat_filtered[j]));
      if (j == kMoveJoint) {
        tracking_error_rad_.add(q_d - s.q[j]);
        reached_offset_rad_.add(s.q[j] - q_move0_[j]);
      } else {
        move_hold_error_max_[j] =
            std::max(move_hold_error_max_[j], std::fabs(s.q[j] - q_move0_[j]));
      }
    }
    // FCI's one hard rule on torque commands, applied here as libfranka's limiter would.
    tau_d = controllers::limitTorqueRate(tau_d, tau_last_, 1e-3);
    bool over_cap = false;
    for (std::size_t j = 0; j < 7; ++j)
      over_cap |= std::fabs(tau_d[static_cast<int>(j)]) > tau_cap_[j];
    controllers::ArmCommand cmd;
    bool last = t >= o_.swing.durationS();
    if (too_fast || over_cap) {
      // Stop now: end the motion with the torque the arm already has (no jump), and let the
      // robot hold itself.
      move_end_ = too_fast ? MoveEnd::kVelocityGuard : MoveEnd::kTorqueCap;
      tau_d = tau_last_;
      last = true;
    }
    for (std::size_t j = 0; j < 7; ++j) {
      cmd.tau_J[j] = tau_d[static_cast<int>(j)];
      move_tau_d_max_[j] = std::max(move_tau_d_max_[j], std::fabs(cmd.tau_J[j]));
    }
    cmd.motion_finished = last;
    const drivers::Status w = arm_.write(now, cmd);
    tau_last_ = tau_d;
    if (!w.ok()) {
      move_end_ = MoveEnd::kRefused;
      move_refusal_ = w.reason;
      move_errors_ = s.last_motion_errors;
      finish();
      return;
    }
    if (last) {
      if (move_end_ == MoveEnd::kNotRun) move_end_ = MoveEnd::kCompleted;
      finish();
    }
  }

  drivers::Arm& arm_;
  const ArmBenchOptions& o_;
  const ArmMoveHook& hook_;
  ArmState state_;
  Phase phase_{Phase::kStream};
  bool done_{false};
  bool phase_started_{false};
  bool have_start_{false};
  bool seen_move_{false};
  TimeNs phase_t0_{0};
  std::array<double, 7> q_move0_{};
  Vector7d tau_last_{Vector7d::Zero()};
};

/// One phase: libfranka's loop for a self-clocked arm, the caller's tick for a bench-clocked one.
void runPhase(drivers::Arm& arm, ArmBenchSink& sink, Phase phase, TimeNs& now,
              const ArmTick& tick) {
  sink.begin(phase);
  if (arm.clocking() == drivers::Clocking::kSelf) {
    arm.runSelfClocked(sink);
    return;
  }
  // Each cycle's command is applied by the tick after it, the last one's too (the move's
  // motion_finished), so the arm is left as the routine left it.
  TimeNs last = -1;
  do {
    sink.onCycle(now, last < 0 ? 0 : now - last);
    last = now;
    now = tick();
  } while (!sink.done());
}

}  // namespace

int runArmBench(drivers::Arm& arm, const std::string& uri, const ArmBenchOptions& o, TimeNs start,
                const ArmTick& tick, const ArmMoveHook& move_hook, std::ostream& out,
                std::ostream& err) {
  out << "bench " << uri << '\n';
  out << "device " << o.device_description << '\n';
  try {
    arm.configure();
  } catch (const std::exception& e) {
    err << "hil: bench: " << uri << ": " << e.what() << '\n';
    return 2;
  }
  ArmBenchSink sink(arm, o, move_hook);
  TimeNs now = start;
  const TimeNs wall0 = drivers::monotonicNs();
  runPhase(arm, sink, Phase::kStream, now, tick);
  const double stream_wall_s = static_cast<double>(drivers::monotonicNs() - wall0) * 1e-9;
  const RobotMode mode_after_stream = sink.mode_end_;

  // --- read-only figures ---
  out << "mode_start " << controllers::toString(sink.mode_start_) << " errors "
      << errorNames(sink.errors_start_) << '\n';
  out << "duration_s " << fixedNumber(stream_wall_s, 3)
      << " (wall clock of the read-only stream)\n";
  out << "states " << sink.stamps.count() << '\n';
  const RunningStats& si = sink.stamps.intervalMs();
  out << "stamp_rate_hz " << fixedNumber(sink.stamps.rateHz(), 2) << '\n';
  out << "stamp_interval_ms mean " << fixedNumber(si.mean, 4) << " jitter "
      << fixedNumber(si.stddev(), 4) << " max " << fixedNumber(si.n > 0 ? si.max : 0.0, 4)
      << " missing " << sink.stamps.missing() << " out_of_order " << sink.stamps.outOfOrder()
      << '\n';
  const RunningStats& ai = sink.arrivals.intervalMs();
  out << "arrival_rate_hz " << fixedNumber(sink.arrivals.rateHz(), 2) << '\n';
  out << "arrival_interval_ms mean " << fixedNumber(ai.mean, 4) << " jitter "
      << fixedNumber(ai.stddev(), 4) << " max " << fixedNumber(ai.n > 0 ? ai.max : 0.0, 4)
      << " (wall clock at the state's delivery)\n";
  for (std::size_t j = 0; j < 7; ++j) {
    const RunningStats& r = sink.tau_ext_rest[j];
    out << "tau_ext joint " << j + 1 << " mean " << fixedNumber(r.mean, 6) << " std "
        << fixedNumber(r.stddev(), 6) << " max_abs " << fixedNumber(r.max_abs, 6) << " Nm\n";
  }
  const controllers::CollisionThresholds& th = o.thresholds;
  const bool thresholds_ok = thresholdsWellFormed(th);
  out << "collision_thresholds torque_lower " << list(th.lower_torque, 1) << " torque_upper "
      << list(th.upper_torque, 1) << " force_lower " << list(th.lower_force, 1) << " force_upper "
      << list(th.upper_force, 1) << (o.move ? " (sent before the move)" : " (not sent: read-only)")
      << '\n';
  // The reference documents no numeric range for setCollisionBehavior: only 0 <= lower <= upper
  // (between them a contact, above upper a reflex), with libfranka's examples using
  // {20,20,18,18,16,14,12} Nm / {20,20,20,25,25,25} N, Nm, and 100 for contact-rich work.
  out << "collision_thresholds_check " << (thresholds_ok ? "ok" : "FAIL")
      << " (finite, 0 <= lower <= upper; no maximum is documented)\n";
  std::string contact_joints;
  for (std::size_t j = 0; j < 7; ++j) {
    if (sink.tau_ext_rest[j].max_abs >= th.lower_torque[j]) {
      contact_joints += (contact_joints.empty() ? "" : ",") + std::to_string(j + 1);
    }
  }
  out << "contact_at_rest joints " << (contact_joints.empty() ? "none" : contact_joints)
      << " flagged_cycles " << sink.contact_at_rest_cycles << '\n';
  out << "mode_after_stream " << controllers::toString(mode_after_stream) << '\n';

  bool ok = sink.stamps.count() >= 2 && sink.not_ok_reads_ == 0 && thresholds_ok &&
            contact_joints.empty() && sink.contact_at_rest_cycles == 0;
  const double rate = sink.stamps.rateHz();
  const bool rate_ok = std::fabs(rate - 1000.0) <= o.rate_tolerance * 1000.0;
  ok = ok && rate_ok;
  const bool mode_ok =
      (sink.mode_start_ == RobotMode::kIdle || sink.mode_start_ == RobotMode::kUserStopped) &&
      !sink.errors_start_.any();
  ok = ok && mode_ok;
  std::string why;
  if (sink.stamps.count() < 2)
    why = "no state";
  else if (!rate_ok)
    why = "state rate off 1 kHz by more than " + fixedNumber(o.rate_tolerance * 100, 0) + " %";
  else if (sink.not_ok_reads_ > 0)
    why = "non-Ok reads";
  else if (!mode_ok)
    why = "the arm is not idle (mode " + std::string(controllers::toString(sink.mode_start_)) + ")";
  else if (!thresholds_ok)
    why = "collision thresholds malformed";
  else if (!contact_joints.empty() || sink.contact_at_rest_cycles > 0)
    why = "contact at rest";
  // A joint near or beyond a limit already while reading fails the bench (and rules out a move).
  for (std::size_t j = 0; j < 7; ++j) {
    const JointLimitMargin& m = sink.margin_worst_[j];
    if (m.status == LimitStatus::kOk) continue;
    ok = false;
    if (why.empty())
      why = "joint " + std::to_string(j + 1) + " " + toString(m.status) + " its limit";
  }

  // --- the move ---
  if (o.move) {
    const SwingProfile& sw = o.swing;
    out << "move_plan joint 7 amplitude_rad " << fixedNumber(sw.amplitude_rad, 6) << " segment_s "
        << fixedNumber(sw.segment_s, 3) << " duration_s " << fixedNumber(sw.durationS(), 3)
        << " peak_velocity_rad_s " << fixedNumber(sw.peakVelocity(), 6) << " guard_rad_s "
        << fixedNumber(o.move_velocity_guard, 3) << '\n';
    out << "move_gains stiffness_Nm_rad " << list(o.stiffness, 1) << " damping_Nms_rad "
        << list(o.damping, 1) << '\n';
    // Refuse before anything moves: the plan beyond the documented limits or near them, a
    // peak speed above the guard, an arm that is not idle.
    const std::size_t j = kMoveJoint;
    const double q0 = sink.q_start_[j];
    const JointLimitMargin up = jointLimitMargin(q0 + sw.amplitude_rad, kPandaQMin[j],
                                                 kPandaQMax[j], o.near_limit_fraction);
    const JointLimitMargin down = jointLimitMargin(q0 - sw.amplitude_rad, kPandaQMin[j],
                                                   kPandaQMax[j], o.near_limit_fraction);
    std::string refuse;
    if (!ok)
      refuse = "the read-only checks failed";
    else if (mode_after_stream != RobotMode::kIdle)
      refuse = "the arm is not idle (mode " +
               std::string(controllers::toString(mode_after_stream)) + ")";
    else if (up.status != LimitStatus::kOk || down.status != LimitStatus::kOk)
      refuse = "joint 7 would come within " + fixedNumber(o.near_limit_fraction * 100, 0) +
               " % of a limit";
    else if (sw.peakVelocity() > o.move_velocity_guard)
      refuse = "the plan's peak speed is above the guard";
    if (!refuse.empty()) {
      out << "move_end not_run (" << refuse << ")\n";
      ok = false;
      if (why.empty()) why = "move not run: " + refuse;
    } else {
      try {
        arm.setCollisionBehavior(th);
        arm.activate();
      } catch (const std::exception& e) {
        err << "hil: bench: " << uri << ": " << e.what() << '\n';
        arm.shutdown();
        return 2;
      }
      runPhase(arm, sink, Phase::kMove, now, tick);
      arm.deactivate();
      // The mode the arm was left in (after motion_finished: idle, once the robot has taken
      // over), read outside any loop.
      ArmState after;
      if (arm.read(now, after).ok()) {
        sink.mode_end_ = after.robot_mode;
        sink.errors_end_ = after.current_errors;
      }
      const RunningStats& te = sink.tracking_error_rad_;
      const RunningStats& ro = sink.reached_offset_rad_;
      const double rms =
          std::sqrt(te.mean * te.mean + (te.n > 1 ? te.m2 / static_cast<double>(te.n) : 0.0));
      out << "move_cycles " << sink.move_cycles_ << " time_s " << fixedNumber(sink.move_time_s_, 3)
          << '\n';
      out << "move_reached_rad min " << fixedNumber(ro.n ? ro.min : 0.0, 6) << " max "
          << fixedNumber(ro.n ? ro.max : 0.0, 6) << " (joint 7, from where it started)\n";
      out << "move_tracking_error_rad max_abs " << fixedNumber(te.max_abs, 6) << " rms "
          << fixedNumber(rms, 6) << " (joint 7)\n";
      out << "move_hold_error_rad " << list(sink.move_hold_error_max_, 6)
          << " (max |q - q_start|, joints 1-7)\n";
      out << "move_peak_velocity_rad_s " << list(sink.move_dq_max_, 6) << '\n';
      out << "move_peak_torque_Nm " << list(sink.move_tau_d_max_, 6)
          << " (commanded, gravity excluded; cap " << list(sink.tau_cap_, 2) << ")\n";
      out << "move_tau_ext_max_Nm " << list(sink.move_tau_ext_max_, 6) << '\n';
      out << "move_end " << toString(sink.move_end_);
      if (sink.move_end_ == MoveEnd::kReflex || sink.move_end_ == MoveEnd::kRefused) {
        out << " mode " << controllers::toString(sink.mode_end_) << " errors "
            << errorNames(sink.move_errors_);
        if (sink.move_end_ == MoveEnd::kRefused) out << " (" << sink.move_refusal_ << ")";
      }
      out << '\n';
      if (sink.move_end_ != MoveEnd::kCompleted) {
        ok = false;
        if (why.empty()) why = std::string("the move ended early: ") + toString(sink.move_end_);
      }
    }
  }

  // --- limits over the whole run ---
  for (std::size_t j = 0; j < 7; ++j) {
    const JointLimitMargin& m = sink.margin_worst_[j];
    out << "joint " << j + 1 << " q_start_rad " << fixedNumber(sink.q_start_[j], 6) << " lower_rad "
        << fixedNumber(kPandaQMin[j], 4) << " upper_rad " << fixedNumber(kPandaQMax[j], 4)
        << " margin_min_rad " << fixedNumber(m.margin_rad, 6) << " to "
        << (m.nearer_is_upper ? "upper" : "lower") << " margin_pct "
        << fixedNumber(m.margin_fraction * 100.0, 2) << " status " << toString(m.status) << '\n';
    if (m.status != LimitStatus::kOk) {
      ok = false;
      if (why.empty())
        why = "joint " + std::to_string(j + 1) + " " + toString(m.status) + " its limit";
    }
  }
  out << "mode_end " << controllers::toString(sink.mode_end_) << " errors "
      << errorNames(sink.errors_end_) << '\n';
  out << "not_ok_reads " << sink.not_ok_reads_ << '\n';
  arm.shutdown();
  out << "result " << (ok ? "ok" : "FAIL") << '\n';
  if (!ok) err << "hil: bench: " << uri << ": " << why << '\n';
  return ok ? 0 : 1;
}

}  // namespace hil::bench
