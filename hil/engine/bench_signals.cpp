// The bench's signals: the handles of every signal a run records (hil signals lists them),
// their values after each cycle, what the criteria observe, and the recording at each signal's
// rate. Real-time after buildSignals: no allocation.
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "hil/engine/bench.hpp"

namespace hil::engine {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::array<double, 7> poseVector(const Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return {
      X.translation().x(), X.translation().y(), X.translation().z(), q.x(), q.y(), q.z(), q.w()};
}

}  // namespace

void Bench::buildSignals() {
  for (const scenario::SignalInfo& info : scenario::listSignals(sc_.stations)) {
    bus_.add(info);
    record_period_.push_back(std::max<std::uint64_t>(
        1, static_cast<std::uint64_t>(std::llround(1000.0 / std::max(info.rate_hz, 1e-3)))));
  }
  for (auto& s : slots_) {
    if (!s) continue;
    const std::string p =
        std::string(scenario::toString(s->station)) + "/" + scenario::toString(s->side) + "/";
    SideSignals& g = s->sig;
    g.q = bus_.find(p + "arm/q");
    g.dq = bus_.find(p + "arm/dq");
    g.tau_J = bus_.find(p + "arm/tau_J");
    g.tau_c = bus_.find(p + "arm/tau_c");
    g.tau_ext = bus_.find(p + "arm/tau_ext");
    g.mode = bus_.find(p + "arm/mode");
    g.palm_pose = bus_.find(p + "arm/palm_pose");
    g.palm_pose_d = bus_.find(p + "arm/palm_pose_d");
    g.controller_mode = bus_.find(p + "arm/controller_mode");
    g.wrench = bus_.find(p + "ft/wrench");
    g.wrench_raw = bus_.find(p + "ft/wrench_raw");
    g.hand_position = bus_.find(p + "hand/position");
    g.hand_position_c = bus_.find(p + "hand/position_c");
    g.hand_current = bus_.find(p + "hand/current");
    g.glove_angle = bus_.find(p + "glove/angle");
    g.glove_flexion = bus_.find(p + "glove/flexion");
    g.glove_brake = bus_.find(p + "glove/brake");
    g.glove_brake_engaged = bus_.find(p + "glove/brake_engaged");
    g.human_force = bus_.find(p + "human/force");
    g.human_torque = bus_.find(p + "human/torque");
    g.human_target = bus_.find(p + "human/target");
    g.human_flexion = bus_.find(p + "human/flexion");
    if (s->station == Station::kOperator) {
      g.op_tau_cmd = bus_.find(p + "ctrl/tau_cmd");
      g.op_tau_h = bus_.find(p + "ctrl/tau_h");
      g.op_tau_lo = bus_.find(p + "ctrl/tau_lo");
      g.op_tau_la = bus_.find(p + "ctrl/tau_la");
      g.op_tau_no = bus_.find(p + "ctrl/tau_no");
      g.op_tau_co = bus_.find(p + "ctrl/tau_co");
      g.op_alpha = bus_.find(p + "ctrl/alpha");
      g.op_q_avatar_pred = bus_.find(p + "ctrl/q_avatar_pred");
      g.op_q_avatar = bus_.find(p + "ctrl/q_avatar");
    } else {
      g.av_tau_cmd = bus_.find(p + "ctrl/tau_cmd");
      g.av_tau_init = bus_.find(p + "ctrl/tau_init");
      g.av_tau_na = bus_.find(p + "ctrl/tau_na");
      g.av_tau_ca = bus_.find(p + "ctrl/tau_ca");
      g.av_state = bus_.find(p + "ctrl/state");
    }
  }
  for (int up = 0; up < 2; ++up) {
    LinkSignals& l = up ? link_up_sig_ : link_down_sig_;
    const std::string p = up ? "link/up/" : "link/down/";
    l.delay = bus_.find(p + "delay");
    l.latency = bus_.find(p + "latency");
    l.outage = bus_.find(p + "outage");
    l.sent = bus_.find(p + "sent");
    l.delivered = bus_.find(p + "delivered");
    l.lost = bus_.find(p + "lost");
  }
}

void Bench::updateSignals(TimeNs now) noexcept {
  for (auto& sp : slots_) {
    if (!sp) continue;
    ArmSlot& s = *sp;
    const SideSignals& g = s.sig;
    const bool is_op = s.station == Station::kOperator;
    const controllers::ArmState* arm = nullptr;
    bool arm_ok = false;
    if (is_op && operator_[idx(s.side)]) {
      const OperatorCycle& c = opCycle(s);
      arm = &c.arm, arm_ok = c.arm_ok;
      bus_.set(g.tau_c, c.command.tau_J);
      bus_.set(g.wrench_raw, c.ft.S_F);
      bus_.set(g.wrench, opHumanWrench(s));
      if (c.arm_ok) {
        const controllers::OperatorArmTerms& k = c.terms;
        bus_.set(g.op_tau_cmd, k.tau_cmd);
        bus_.set(g.op_tau_h, k.tau_h);
        bus_.set(g.op_tau_lo, k.tau_lo);
        bus_.set(g.op_tau_la, k.tau_la);
        bus_.set(g.op_tau_no, k.tau_no);
        bus_.set(g.op_tau_co, k.tau_co);
        bus_.set(g.op_alpha, k.alpha);
        bus_.set(g.op_q_avatar_pred, k.q_avatar_pred);
        bus_.set(g.op_q_avatar, k.q_avatar);
      }
      if (c.glove_ok) {
        bus_.set(g.glove_angle, c.glove.angle);
        std::array<double, 5> engaged{};
        for (std::size_t f = 0; f < 5; ++f) engaged[f] = c.glove.brake_engaged[f] ? 1.0 : 0.0;
        bus_.set(g.glove_brake_engaged, engaged);
      }
      if (s.worn_glove) bus_.set(g.glove_flexion, s.worn_glove->flexion());
      std::array<double, 5> brake{};
      for (std::size_t f = 0; f < 5; ++f) brake[f] = c.brakes.brake[f] ? 1.0 : 0.0;
      bus_.set(g.glove_brake, brake);
      if (human_[idx(s.side)]) {
        const HumanWrench& w = human_wrench_[idx(s.side)];
        bus_.set(g.human_force, w.S_f);
        bus_.set(g.human_torque, w.S_m);
        bus_.set(g.human_target, poseVector(human_target_[idx(s.side)].X_SH_d));
        bus_.set(g.human_flexion, human_target_[idx(s.side)].flexion);
      }
    } else if (!is_op && avatar_[idx(s.side)]) {
      const AvatarCycle& c = avCycle(s);
      arm = &c.arm, arm_ok = c.arm_ok;
      bus_.set(g.tau_c, c.command.tau_J);
      bus_.set(g.wrench_raw, c.ft.S_F);
      bus_.set(g.wrench, c.H_F);
      bus_.set(g.controller_mode, static_cast<double>(avMode(s)));
      if (c.arm_ok) {
        const controllers::AvatarArmTerms& k = c.terms;
        bus_.set(g.av_tau_cmd, k.tau_cmd);
        bus_.set(g.av_tau_init, k.tau_init);
        bus_.set(g.av_tau_na, k.tau_na);
        bus_.set(g.av_tau_ca, k.tau_ca);
        bus_.set(g.av_state, static_cast<double>(avMode(s)));
      }
      if (c.command_received) {
        bus_.set(g.palm_pose_d, poseVector(s.X_WS.inverse() * s.X_WR * c.X_RH_d));
      }
      if (c.hand_ok) {
        const std::size_t n = c.hand.channel_count;
        bus_.set(g.hand_position, std::span<const double>(c.hand.position.data(), n));
        bus_.set(g.hand_current, std::span<const double>(c.hand.current.data(), n));
        bus_.set(g.hand_position_c, std::span<const double>(c.hand_command.position_d.data(), n));
      }
    }
    if (arm && arm_ok) {
      bus_.set(g.q, arm->q);
      bus_.set(g.dq, arm->dq);
      bus_.set(g.tau_J, arm->tau_J);
      bus_.set(g.tau_ext, arm->tau_ext_hat_filtered);
      bus_.set(g.mode, static_cast<double>(arm->robot_mode));
    }
    bus_.set(g.palm_pose, poseVector(s.X_WS.inverse() * s.world->pose(s.hand_body)));
  }
  for (int up = 0; up < 2; ++up) {
    const LinkSignals& l = up ? link_up_sig_ : link_down_sig_;
    double sent = 0, delivered = 0, lost = 0, delay = 0;
    for (Side side : scenario::kSides) {
      const link::LinkCounters& c = up ? up_[idx(side)]->counters() : down_[idx(side)]->counters();
      sent += static_cast<double>(c.sent);
      delivered += static_cast<double>(c.delivered);
      lost += static_cast<double>(c.lost + c.blocked);
      double age = kNaN;
      const ArmSlot* av = slots_[armIndex(Station::kAvatar, side)].get();
      const ArmSlot* op = slots_[armIndex(Station::kOperator, side)].get();
      if (up && avatar_[idx(side)]) age = avCycle(*av).command_age;
      if (!up && operator_[idx(side)]) age = opCycle(*op).down_age;
      if (std::isfinite(age)) delay = std::max(delay, age);
    }
    if (role_) {
      // One station over UDP: this process knows what it sent in one direction (through the
      // impairment: sent, lost or blocked) and what it received in the other; not the rest.
      const bool sending = (up == 1) == (*role_ == Station::kOperator);
      sent = delivered = lost = kNaN;
      if (sending) {
        sent = lost = 0.0;
        for (Side side : scenario::kSides) {
          const auto ws = static_cast<link::wire::Side>(idx(side));
          const link::LinkCounters* c =
              op_ep_ ? op_ep_->impairmentCounters(ws) : av_ep_->impairmentCounters(ws);
          if (!c) continue;
          sent += static_cast<double>(c->sent);
          lost += static_cast<double>(c->lost + c->blocked);
        }
        delay = kNaN;  // the receiver's
      } else {
        delivered = static_cast<double>(op_ep_ ? op_ep_->rxCounters().received
                                               : av_ep_->rxCounters().received);
      }
    }
    bus_.set(l.sent, sent);
    bus_.set(l.delivered, delivered);
    bus_.set(l.lost, lost);
    bus_.set(l.delay, delay);
    const std::array<double, 2>& lat = link_latency_[static_cast<std::size_t>(up)];
    bus_.set(l.latency, std::isnan(lat[0])   ? lat[1]
                        : std::isnan(lat[1]) ? lat[0]
                                             : std::max(lat[0], lat[1]));
    const std::size_t u = static_cast<std::size_t>(up);
    bus_.set(l.outage, now >= outage_from_[u] && now < outage_until_[u] ? 1.0 : 0.0);
  }
}

const OperatorCycle& Bench::opCycle(const ArmSlot& s) const noexcept {
  return s.loop ? s.loop->snapshot.front().op : operator_[idx(s.side)]->cycle();
}

const AvatarCycle& Bench::avCycle(const ArmSlot& s) const noexcept {
  return s.loop ? s.loop->snapshot.front().av : avatar_[idx(s.side)]->cycle();
}

Vector6d Bench::opHumanWrench(const ArmSlot& s) const noexcept {
  return s.loop ? s.loop->snapshot.front().H_F_human : operator_[idx(s.side)]->output().H_F_human;
}

controllers::AvatarArmMode Bench::avMode(const ArmSlot& s) const noexcept {
  return s.loop ? s.loop->snapshot.front().av_mode : avatar_[idx(s.side)]->output().mode;
}

bool Bench::loopSilent(const ArmSlot& s) const noexcept {
  if (!s.loop || s.loop_silent_cycles < 20) return false;
  const SlotSnapshot& last = s.loop->snapshot.front();
  const controllers::ArmState& arm = s.station == Station::kAvatar ? last.av.arm : last.op.arm;
  const bool recovering =
      arm.robot_mode == controllers::RobotMode::kReflex ||
      arm.robot_mode == controllers::RobotMode::kAutomaticErrorRecovery ||
      (s.station == Station::kAvatar && last.av_mode == controllers::AvatarArmMode::kRecovering);
  return !recovering;
}

void Bench::observe(TimeNs now) noexcept {
  fillObservation(now);
  for (auto& c : criteria_) c->observe(obs_);
}

void Bench::fillObservation(TimeNs now) noexcept {
  obs_.t = static_cast<double>(now) * 1e-9;
  for (std::size_t i = 0; i < 4; ++i) {
    ArmObservation& a = obs_.arms[i];
    const ArmSlot* s = slots_[i].get();
    a.present = s != nullptr;
    if (!s) continue;
    a.limits = s->limits;
    a.X_SH = s->X_WS.inverse() * s->world->pose(s->hand_body);
    if (s->station == Station::kOperator && operator_[idx(s->side)]) {
      const OperatorCycle& c = opCycle(*s);
      a.state_valid = c.arm_ok;
      a.state = c.arm;
      a.mode = c.arm.robot_mode;
      a.teleop = c.arm.robot_mode == controllers::RobotMode::kMove;
      a.tau_d = c.command.tau_J;
      a.wrote = c.arm_ok && c.arm.robot_mode == controllers::RobotMode::kMove;

      // The rendered force: the force part of the avatar wrench that tau_h = J^T F renders.
      const double gain = operator_[idx(s->side)]->config().arm.feedback_gain;
      obs_.rendered_force[idx(s->side)] = c.rendering ? gain * c.H_F_avatar.head<3>().norm() : 0.0;
      obs_.glove_present[idx(s->side)] = c.glove_ok;
      obs_.device_ok[i] = {c.arm_ok, c.ft_ok, false, c.glove_ok};
      obs_.brake_engaged[idx(s->side)] = c.glove.brake_engaged;
    } else if (s->station == Station::kAvatar && avatar_[idx(s->side)]) {
      const AvatarCycle& c = avCycle(*s);
      a.state_valid = c.arm_ok;
      a.state = c.arm;
      a.mode = c.arm.robot_mode;
      a.teleop = avMode(*s) == controllers::AvatarArmMode::kTeleop;
      a.has_goal = c.command_received;
      a.X_SH_d = s->X_WS.inverse() * s->X_WR * c.X_RH_d;
      a.tau_d = c.command.tau_J;
      a.wrote = c.wrote;

      obs_.avatar_palm_W[idx(s->side)] = s->world->pose(s->hand_body);
      obs_.device_ok[i] = {c.arm_ok, c.ft_ok, c.hand_ok, false};
    }
  }
  if (threaded_) {
    for (std::size_t i = 0; i < 4; ++i) {
      ArmSlot* s = slots_[i].get();
      if (!s) continue;
      ArmObservation& a = obs_.arms[i];
      if (loopSilent(*s)) a.state_valid = false;
      a.rate_by_loop = true;
      // A self-clocked arm's loop that has not run for as long as FCI tolerates lost packets
      // (20 cycles): its arm, and the devices its station reads, are not answering. Except
      // while libfranka's error recovery runs: a blocking command, no callbacks meanwhile.
      if (loopSilent(*s)) obs_.device_ok[i] = {};
      if (s->loop) {
        a.max_torque_rate = s->loop->snapshot.front().max_torque_rate;
      } else {
        s->world_rate.track(a.wrote, a.tau_d);
        a.max_torque_rate = s->world_rate.max_rate;
      }
    }
  }
  for (std::size_t i = 0; i < object_ids_.size(); ++i)
    obs_.objects_W[i] = object_ids_[i].world->pose(object_ids_[i].id);
}

void Bench::record(std::uint64_t tick, TimeNs now, const SignalBus& bus) noexcept {
  if (!recorder_ || !std::isnan(recording_failed_at_)) return;
  for (std::size_t i = 0; i < record_handles_.size(); ++i) {
    if (tick % record_period_[i] != 0) continue;
    if (!recorder_->record(record_handles_[i], now, bus.values(SignalId{static_cast<int>(i)}))) {
      recording_failed_at_ = static_cast<double>(now) * 1e-9;
      return;
    }
  }
}

}  // namespace hil::engine
