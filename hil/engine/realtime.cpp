// The real-time runtime: what runs a scenario that has a real device (or emulated ones under
// --realtime). Three kinds of thread, none of which waits for another:
//
//   the world loop     (one thread) steps both stations' worlds (operator's first) at 1 kHz
//                      against absolute deadlines on CLOCK_MONOTONIC, and with them the
//                      simulated devices, the emulators,
//                      the modelled human, the actions, the stations of every bench-clocked
//                      side (simulated arms and bench-clocked real drivers: RDT, SVH, SMP, read
//                      and written by the station that uses them), and both directions of the
//                      in-process link; after each cycle it publishes a Frame (the signal bus,
//                      the criteria's observation, the event times).
//   self-clocked arms  (a thread each: FCI) run their station inside the driver's own 1 kHz
//                      callback (SelfClockedLoop::onCycle), as the paper's per-arm loops do.
//                      Link messages reach them and leave them through SPSC queues that the
//                      world loop serves on its grid; their station's cycle goes back to the
//                      world loop's signals in a triple buffer.
//   the supervisor     (the calling thread) takes the newest Frame every millisecond, and there
//                      evaluates the condition triggers (firing events through a queue to the
//                      world loop, which applies the actions), the criteria and the recording.
//                      It never stalls a loop: a frame it misses is counted and skipped.
//
// Time. Every loop stamps with the bench clock: CLOCK_MONOTONIC since the run's start t0, in
// ns. The world loop's tick k is at t0 + k ms and the world's time is k ms, so simulated and
// wall time agree to the loop's lateness; a self-clocked loop stamps with the wall clock at
// its callback. Sample ages (F/T freshness, link staleness) are thus judged on the wall clock.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "drivers/monotonic_clock.hpp"
#include "hil/engine/bench.hpp"
#include "hil/runtime/cycle_probe.hpp"

namespace hil::engine {

namespace {

constexpr TimeNs kPeriodNs = kCycleNs;

bool hasRealDevice(const scenario::Scenario& s) {
  for (Station st : {Station::kOperator, Station::kAvatar}) {
    for (Side side : scenario::kSides) {
      for (DeviceKind k :
           {DeviceKind::kArm, DeviceKind::kFt, DeviceKind::kHand, DeviceKind::kGlove}) {
        if (s.stations.binding(st, side, k).kind == DeviceBinding::Kind::kReal) return true;
      }
    }
  }
  return false;
}

bool hasSelfClockedArm(const scenario::Scenario& s) {
  for (Station st : {Station::kOperator, Station::kAvatar}) {
    for (Side side : scenario::kSides) {
      if (isSelfClockedArm(s, st, side)) return true;
    }
  }
  return false;
}

}  // namespace

bool isSelfClockedArm(const scenario::Scenario& s, Station station, Side side) {
  const DeviceBinding& b = s.stations.binding(station, side, DeviceKind::kArm);
  if (b.kind != DeviceBinding::Kind::kReal) return false;
  const devices::DeviceEntry* e = devices::findDeviceForUri(b.uri);
  return e && e->clocking == drivers::Clocking::kSelf;
}

bool Bench::needsRealtime(const scenario::Scenario& s, const RunOptions& o) {
  if (o.station) return true;  // one station against its peer process: the wall clock
  if (!hasRealDevice(s)) return false;
  // A real device runs on the wall clock; so does a self-clocked arm, emulated or not (its
  // loop is its own). Emulated bench-clocked devices keep lockstep unless --realtime asks.
  return !o.emulate || hasSelfClockedArm(s) || o.realtime > 0.0;
}

void TorqueRateTracker::track(bool wrote, const std::array<double, 7>& tau) noexcept {
  // FCI's check: backward Euler over its 1 ms cycle, between commands it receives in a row.
  if (wrote && had_last) {
    for (std::size_t j = 0; j < 7; ++j) {
      max_rate[j] = std::max(max_rate[j], std::abs(tau[j] - tau_last[j]) / 1e-3);
    }
  }
  had_last = wrote;
  if (wrote) tau_last = tau;
}

void SelfClockedLoop::onCycle(TimeNs device_now, TimeNs /*dt*/) noexcept {
  runtime::CycleProbe* probe = runtime::g_cycle_probe.load(std::memory_order_relaxed);
  if (probe) probe->begin(runtime::LoopKind::kArm);
  const TimeNs wall = drivers::monotonicNs();
  const TimeNs now = wall - t0_;
  // Lateness against the device's own grid: how much later than its earliest callback, relative
  // to the device's clock, this one came.
  const TimeNs offset = wall - device_now;
  if (offset_min_ < 0 || offset < offset_min_) offset_min_ = offset;
  if (now >= slot_.stalled_until.load(std::memory_order_relaxed)) {
    SlotSnapshot& snap = snapshot.back();
    if (slot_.station == Station::kOperator) {
      OperatorSideStation& op = *bench_.operator_[idx(slot_.side)];
      std::optional<link::DownMessage> down;
      Envelope<link::DownMessage> e;
      while (down_in.pop(e)) down = e.message;
      link::UpMessage& up = bench_.up_msg_[idx(slot_.side)];
      if (op.step(now, down, up) && !up_out.push({now, up})) ++outbox_full;
      snap.op = op.cycle();
      snap.H_F_human = op.output().H_F_human;
      rate_.track(op.cycle().arm_ok && op.cycle().arm.robot_mode == controllers::RobotMode::kMove,
                  op.cycle().command.tau_J);
    } else {
      AvatarSideStation& av = *bench_.avatar_[idx(slot_.side)];
      std::optional<link::UpMessage> up;
      Envelope<link::UpMessage> e;
      while (up_in.pop(e)) up = e.message;
      link::DownMessage& down = bench_.down_msg_[idx(slot_.side)];
      if (av.step(now, up, down) && !down_out.push({now, down})) ++outbox_full;
      snap.av = av.cycle();
      snap.av_mode = av.output().mode;
      rate_.track(av.cycle().wrote, av.cycle().command.tau_J);
    }
    snap.valid = true;
    snap.max_torque_rate = rate_.max_rate;
    snapshot.publish();
  }
  stats.cycle(offset - offset_min_, drivers::monotonicNs() - wall, kPeriodNs);
  if (probe) probe->end(runtime::LoopKind::kArm);
}

void Bench::threadedCycle(TimeNs now) noexcept {
  const double t = static_cast<double>(now) * 1e-9;
  std::uint32_t requested = 0;
  while (fire_requests_.pop(requested)) {
    if (requested < events_.size() && !events_[requested].fired) fire(events_[requested], now);
  }
  for (EventState& e : events_) {
    if (!e.fired && e.event->at && t >= *e.event->at - 0.5e-3) fire(e, now);
  }
  applyActions(now);
  applyHuman(now);
  if (role_) {
    stationLinkCycle(now);
    finishThreadedCycle(now);
    return;
  }

  // What the self-clocked loops sent since the last cycle goes onto the links first.
  for (Side side : scenario::kSides) {
    if (ArmSlot* op = slot(Station::kOperator, side); op && op->loop) {
      Envelope<link::UpMessage> e;
      while (op->loop->up_out.pop(e)) up_[idx(side)]->send(e.sent, e.message);
    }
    if (ArmSlot* av = slot(Station::kAvatar, side); av && av->loop) {
      Envelope<link::DownMessage> e;
      while (av->loop->down_out.pop(e)) down_[idx(side)]->send(e.sent, e.message);
    }
  }
  for (Side side : scenario::kSides) {
    OperatorSideStation* op = operator_[idx(side)].get();
    ArmSlot* s = slot(Station::kOperator, side);
    if (!op) continue;
    const std::optional<link::DownMessage> down = down_[idx(side)]->receive(now);
    if (down) link_latency_[0][idx(side)] = static_cast<double>(now - down->sent) * 1e-9;
    if (s->loop) {
      if (down && !s->loop->down_in.push({now, *down})) ++s->loop->inbox_full;
      continue;
    }
    if (now < s->stalled_until.load(std::memory_order_relaxed)) continue;
    if (op->step(now, down, up_msg_[idx(side)])) up_[idx(side)]->send(now, up_msg_[idx(side)]);
  }
  for (Side side : scenario::kSides) {
    AvatarSideStation* av = avatar_[idx(side)].get();
    ArmSlot* s = slot(Station::kAvatar, side);
    if (!av) continue;
    const std::optional<link::UpMessage> up = up_[idx(side)]->receive(now);
    if (up) link_latency_[1][idx(side)] = static_cast<double>(now - up->sent) * 1e-9;
    if (s->loop) {
      if (up && !s->loop->up_in.push({now, *up})) ++s->loop->inbox_full;
      continue;
    }
    if (now < s->stalled_until.load(std::memory_order_relaxed)) continue;
    if (av->step(now, up, down_msg_[idx(side)])) down_[idx(side)]->send(now, down_msg_[idx(side)]);
  }
  finishThreadedCycle(now);
}

void Bench::finishThreadedCycle(TimeNs now) noexcept {
  for (auto& s : slots_) {
    if (!s || !s->loop) continue;
    s->loop_silent_cycles = s->loop->snapshot.fetch() ? 0 : s->loop_silent_cycles + 1;
    const SlotSnapshot& snap = s->loop->snapshot.front();
    const OperatorCycle& op = snap.op;
    const AvatarCycle& av = snap.av;
    const bool ok = s->station == Station::kAvatar ? av.arm_ok : op.arm_ok;
    const controllers::ArmState& a = s->station == Station::kAvatar ? av.arm : op.arm;
    if (s->kinematic && snap.valid && ok) {
      s->kinematic->follow(controllers::toVector(a.q), controllers::toVector(a.dq));
    }
  }
  updateSignals(now);
  fillObservation(now);
}

void Bench::publishFrame(std::uint64_t tick, TimeNs now) noexcept {
  Frame& f = frames_->back();
  f.tick = tick;
  f.now = now;
  const std::span<const double> v = bus_.raw();
  std::copy(v.begin(), v.end(), f.values.begin());
  f.obs.t = obs_.t;
  f.obs.arms = obs_.arms;
  f.obs.rendered_force = obs_.rendered_force;
  f.obs.brake_engaged = obs_.brake_engaged;
  f.obs.glove_present = obs_.glove_present;
  std::copy(obs_.objects_W.begin(), obs_.objects_W.end(), f.obs.objects_W.begin());
  f.obs.avatar_palm_W = obs_.avatar_palm_W;
  f.obs.device_ok = obs_.device_ok;
  std::copy(w_times_.fired.begin(), w_times_.fired.end(), f.fired.begin());
  std::copy(w_times_.ends.begin(), w_times_.ends.end(), f.ends.begin());
  if (sample_poses_) view_.samplePoses(f.poses);
  frames_->publish();
  if (scene_ && tick % scene_period_ == 0) {
    std::uint32_t i = 0;
    if (scene_free_.pop(i)) {
      view_.samplePoses(scene_ring_[i]);
      scene_ring_t_[i] = now;
      (void)scene_full_.push(i);  // cannot be full: the ring has fewer slots than the queue
    } else {
      ++scene_samples_lost_;
    }
  }
}

void Bench::worldLoop(const RunOptions& /*options*/, std::uint64_t ticks) noexcept {
  for (std::uint64_t k = 0; !world_stop_.load(std::memory_order_relaxed); ++k) {
    const TimeNs deadline = t0_ + static_cast<TimeNs>(k) * kPeriodNs;
    drivers::sleepUntilNs(deadline);
    const TimeNs woke = drivers::monotonicNs();
    runtime::CycleProbe* probe = runtime::g_cycle_probe.load(std::memory_order_relaxed);
    if (probe) probe->begin(runtime::LoopKind::kWorld);
    const TimeNs now = worldTime();
    if (k < ticks) {
      applyEmulatorFaults(now);
      threadedCycle(now);
      applyDeviceSettings();
      publishFrame(k, now);
    } else if (k == ticks) {
      world_done_.store(true, std::memory_order_release);
    }
    emulators_.pumpCommands(now);
    stepWorlds();
    emulators_.pump(worldTime());
    world_stats_.cycle(woke - deadline, drivers::monotonicNs() - woke, kPeriodNs);
    if (probe) probe->end(runtime::LoopKind::kWorld);
  }
}

void Bench::observeFrame(const Frame& f) noexcept {
  const sim::PoseSample& p = f.poses;
  std::copy(p.X_WO.begin(), p.X_WO.end(), sup_poses_.X_WO.begin());
  std::copy(p.parked.begin(), p.parked.end(), sup_poses_.parked.begin());
  std::copy(p.contacts.begin(), p.contacts.end(), sup_poses_.contacts.begin());
  sup_poses_.contact_count = p.contact_count;
  sup_poses_.valid = p.valid;
  try {
    // Events the world loop fired since the last frame the supervisor saw (it may skip frames:
    // the times are the world's, so markers and frames still land where the events were).
    for (std::size_t i = 0; i < events_.size(); ++i) {
      if (std::isnan(event_times_.fired[i]) && !std::isnan(f.fired[i])) {
        observer_->onEvent(events_[i].event->id, f.fired[i]);
      }
    }
    observer_->onCycle(static_cast<double>(f.now) * 1e-9, sup_bus_);
  } catch (const std::exception& e) {
    observer_error_ = e.what();
  } catch (...) {
    observer_error_ = "unknown exception";
  }
  if (!observer_error_.empty()) observer_ = nullptr;  // never stops the run; the result says so
}

void Bench::superviseFrame(const Frame& f) noexcept {
  sup_bus_.assignRaw(f.values);
  sup_obs_.t = f.obs.t;
  sup_obs_.arms = f.obs.arms;
  sup_obs_.rendered_force = f.obs.rendered_force;
  sup_obs_.brake_engaged = f.obs.brake_engaged;
  sup_obs_.glove_present = f.obs.glove_present;
  std::copy(f.obs.objects_W.begin(), f.obs.objects_W.end(), sup_obs_.objects_W.begin());
  sup_obs_.avatar_palm_W = f.obs.avatar_palm_W;
  sup_obs_.device_ok = f.obs.device_ok;
  if (observer_) observeFrame(f);
  std::copy(f.fired.begin(), f.fired.end(), event_times_.fired.begin());
  std::copy(f.ends.begin(), f.ends.end(), event_times_.ends.begin());

  // Condition triggers, on the sampled bus: a rising edge, then the delay, then a request to the
  // world loop (which fires it at its next cycle).
  for (std::size_t i = 0; i < events_.size(); ++i) {
    EventState& e = events_[i];
    if (!e.event->when || sup_state_[i] == 2 || !std::isnan(f.fired[i])) continue;
    if (sup_state_[i] == 0) {
      const bool holds = conditionHolds(sup_bus_, e.signal, *e.event->when);
      if (holds && !sup_was_true_[i]) {
        sup_state_[i] = 1;
        sup_fire_at_[i] = f.now + toNs(e.event->delay);
      }
      sup_was_true_[i] = holds ? 1 : 0;
    }
    if (sup_state_[i] == 1 && f.now >= sup_fire_at_[i]) {
      if (fire_requests_.push(static_cast<std::uint32_t>(i))) {
        sup_state_[i] = 2;
      } else {
        ++fire_requests_lost_;  // tried again with the next frame
      }
    }
  }
  for (auto& c : criteria_) c->observe(sup_obs_);
  for (DeviceWatch& d : device_watch_) {
    if (sup_obs_.device_ok[d.slot][d.kind]) {
      d.last_ok = sup_obs_.t;
    } else if (!std::isnan(d.last_ok) && std::isnan(d.lost_at)) {
      d.lost_at = sup_obs_.t;  // it answered before: it stopped (a device not yet up is not)
    }
  }
  record(f.tick, f.now, sup_bus_);
  drainScene();
}

void Bench::drainScene() noexcept {
  // The world loop's pose samples at the scene rate, in order, each handed back once written.
  std::uint32_t i = 0;
  while (scene_full_.pop(i)) {
    recordScene(scene_ring_t_[i], scene_ring_[i]);
    (void)scene_free_.push(i);  // cannot be full: the ring has fewer slots than the queue
  }
}

CriterionResult Bench::devicesAnswered() const {
  CriterionResult r;
  r.id = "devices-answer";
  r.type = "devices";
  r.description = "every real device keeps answering (checked in every real-time run)";
  r.expected = "all " + std::to_string(device_watch_.size()) + " real device(s) answer to the end";
  r.passed = true;
  std::string lost;
  for (const DeviceWatch& d : device_watch_) {
    if (std::isnan(d.last_ok)) {
      r.passed = false;
      lost += (lost.empty() ? "" : "; ") + d.name + " never answered";
      continue;
    }
    if (std::isnan(d.lost_at)) continue;
    r.passed = false;
    if (!r.t) r.t = d.lost_at;
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  " stopped answering at t = %.3f s (last good cycle %.3f s): its station "
                  "took its safe state then",
                  d.lost_at, d.last_ok);
    lost += (lost.empty() ? "" : "; ") + d.name + buf;
    r.figures.push_back({d.name + "_lost_at", d.lost_at, "s"});
  }
  r.actual = r.passed ? "all answered" : lost;
  return r;
}

void Bench::runRealtime(const RunOptions& options, ScenarioResult& result) {
  threaded_ = true;
  // The supervisor's copies, sized once, and first: finish() reads them even when the set-up
  // below throws.
  sup_bus_ = bus_;
  sup_obs_ = obs_;
  sup_obs_.bus = &sup_bus_;
  sup_obs_.events = &event_times_;
  w_times_ = event_times_;
  sup_state_.assign(events_.size(), 0);
  sup_was_true_.assign(events_.size(), 0);
  sup_fire_at_.assign(events_.size(), 0);
  // The observer (a report) runs on the supervisor; it draws from sampled poses, never the world.
  observer_ = options.observer;
  sample_poses_ = observer_ != nullptr;
  if (observer_) {
    view_.preparePoseSample(sup_poses_);
    observer_->usePoseSamples(&sup_poses_);
    observer_->onStart(sc_, view_, bus_);
  }
  openRecording(options, result);
  if (scene_) {
    // The scene's pose samples travel in a ring of their own, not in the frames: the
    // supervisor skips frames when it falls behind, and a skipped frame would lose the scene's
    // instant. The world loop takes a free slot at each scene tick (none free: the sample is
    // lost and counted, the loop never waits), the supervisor writes it and frees it.
    scene_ring_.resize(kSceneRing);
    scene_ring_t_.assign(kSceneRing, 0);
    for (std::uint32_t i = 0; i < kSceneRing; ++i) {
      view_.preparePoseSample(scene_ring_[i], scene_contacts_.size());
      (void)scene_free_.push(i);
    }
  }
  resolveEmulatorFaults(options);
  if (options.station) openStationLink(*options.station);
  const std::uint64_t ticks = static_cast<std::uint64_t>(std::llround(sc_.duration * 1000.0));

  Frame proto;
  proto.values.assign(bus_.raw().size(), 0.0);
  proto.obs = obs_;
  proto.fired = event_times_.fired;
  proto.ends = event_times_.ends;
  if (sample_poses_) proto.poses = sup_poses_;
  frames_ = std::make_unique<runtime::TripleBuffer<Frame>>(proto);

  emulators_.startRun();
  emulators_.pump(worldTime());
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const ArmSlot* s = slots_[i].get();
    if (!s) continue;
    const std::string name =
        std::string(scenario::toString(s->station)) + "/" + scenario::toString(s->side) + "/";
    const std::pair<const devices::DeviceInstance*, const char*> real[] = {
        {&s->real_arm, "arm"},
        {&s->real_ft, "ft"},
        {&s->real_hand, "hand"},
        {&s->real_glove, "glove"}};
    for (std::size_t k = 0; k < 4; ++k) {
      if (real[k].first->driver) device_watch_.push_back({i, k, name + real[k].second});
    }
  }
  // Start a little ahead, so every thread is up before the first deadline.
  t0_ = drivers::monotonicNs() + 5 * kPeriodNs;
  if (options.station && options.station->start_at) {
    // Both stations' t = 0 at one instant: their events and criteria windows line up.
    station_start_late_ = std::max<TimeNs>(0, t0_ - *options.station->start_at);
    t0_ = std::max(t0_, *options.station->start_at);
  }
  for (auto& sp : slots_) {
    if (!sp || sp->arm->clocking() != drivers::Clocking::kSelf) continue;
    ArmSlot& s = *sp;
    s.loop = std::make_unique<SelfClockedLoop>(*this, s, t0_);
  }
  // --rt: what the loops get (a refusal was warned about, or refused, before the run).
  const runtime::RtOptions& rt = options.rt;
  const auto cpuFor = [&rt](std::size_t loop) {
    return rt.cpus.empty() ? -1 : rt.cpus[loop % rt.cpus.size()];
  };
  if (rt.enabled) rt_memory_locked_ = runtime::lockMemory().empty();
  std::thread world([this, &options, ticks, &rt, cpuFor] {
    if (rt.enabled) rt_loops_ += runtime::makeThreadRealtime(rt.priority - 1, cpuFor(0)).empty();
    worldLoop(options, ticks);
  });
  std::size_t loop_index = 0;
  for (auto& sp : slots_) {
    if (!sp || !sp->loop) continue;
    ArmSlot& s = *sp;
    const int cpu = cpuFor(++loop_index);
    s.loop->thread = std::thread([this, &s, &rt, cpu] {
      if (rt.enabled) rt_loops_ += runtime::makeThreadRealtime(rt.priority, cpu).empty();
      try {
        drivers::sleepUntilNs(s.loop->t0());
        s.arm->runSelfClocked(*s.loop);
      } catch (const std::exception& e) {
        s.loop->error = e.what();
      }
    });
  }

  std::uint64_t seen = 0;
  bool any = false;
  for (std::uint64_t k = 0;; ++k) {
    if (options.stop && options.stop()) {
      result.error =
          "interrupted by a signal at t = " + std::to_string(static_cast<double>(seen) * 1e-3) +
          " s";
      break;
    }
    const TimeNs deadline = t0_ + static_cast<TimeNs>(k) * kPeriodNs + kPeriodNs / 2;
    drivers::sleepUntilNs(deadline);
    const TimeNs woke = drivers::monotonicNs();
    const bool done = world_done_.load(std::memory_order_acquire);
    if (frames_->fetch()) {
      const Frame& f = frames_->front();
      if (any && f.tick > seen + 1) frames_dropped_ += f.tick - seen - 1;
      seen = f.tick;
      any = true;
      superviseFrame(f);
      result.simulated_s = static_cast<double>(seen + 1) * 1e-3;
      if (options.progress && (seen + 1) % 1000 == 0) options.progress(result.simulated_s);
    } else if (done) {
      break;  // the last frame is in
    }
    sup_stats_.cycle(woke - deadline, drivers::monotonicNs() - woke, kPeriodNs);
  }
  // Stop the arms while the world still runs (their motions end cleanly), then the world.
  for (auto& sp : slots_) {
    if (sp && sp->loop) sp->arm->stopSelfClocked();
  }
  for (auto& sp : slots_) {
    if (sp && sp->loop && sp->loop->thread.joinable()) sp->loop->thread.join();
  }
  world_stop_.store(true, std::memory_order_relaxed);
  world.join();
  drainScene();  // what the world loop sampled after the supervisor's last frame
  for (auto& sp : slots_) {
    if (sp && sp->loop && !sp->loop->error.empty() && result.error.empty()) {
      result.error = sp->scope + " arm loop: " + sp->loop->error;
    }
  }
  closeRecording(result);
  wireFigures(result);
  linkFigures(result);
  if (role_) stationFigures(result);
  realtimeFigures(result);
}

void Bench::realtimeFigures(ScenarioResult& result) const {
  const auto add = [&result](const std::string& loop, const runtime::LoopStats& s) {
    result.figures.push_back(
        {loop + "_late_p50", static_cast<double>(s.lateness.percentile(0.5)) * 1e-9, "s"});
    result.figures.push_back(
        {loop + "_late_p99", static_cast<double>(s.lateness.percentile(0.99)) * 1e-9, "s"});
    result.figures.push_back(
        {loop + "_late_max", static_cast<double>(s.lateness.max()) * 1e-9, "s"});
    result.figures.push_back(
        {loop + "_compute_p99", static_cast<double>(s.compute.percentile(0.99)) * 1e-9, "s"});
    result.figures.push_back({loop + "_overruns", static_cast<double>(s.overruns), "cycles"});
    result.figures.push_back({loop + "_cycles", static_cast<double>(s.lateness.count()), "cycles"});
  };
  add("loop_world", world_stats_);
  add("loop_supervisor", sup_stats_);
  for (const auto& sp : slots_) {
    if (!sp || !sp->loop) continue;
    const std::string loop = "loop_" + std::string(scenario::toString(sp->station)) + "_" +
                             scenario::toString(sp->side) + "_arm";
    add(loop, sp->loop->stats);
    // Link messages a full queue refused (64 deep: only a loop stalled for 64 ms fills one).
    result.figures.push_back({loop + "_messages_refused",
                              static_cast<double>(sp->loop->outbox_full + sp->loop->inbox_full),
                              "messages"});
  }
  result.figures.push_back(
      {"supervisor_frames_dropped", static_cast<double>(frames_dropped_), "frames"});
  result.figures.push_back({"rt_loops", static_cast<double>(rt_loops_.load()), "threads"});
  if (scene_) {
    result.figures.push_back(
        {"scene_samples_lost", static_cast<double>(scene_samples_lost_), "samples"});
  }
  result.figures.push_back({"rt_memory_locked", rt_memory_locked_ ? 1.0 : 0.0, ""});
}

}  // namespace hil::engine
