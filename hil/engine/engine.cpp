#include "hil/engine/engine.hpp"
#include <algorithm>

// The loop: one cycle of the lockstep contract (engine.hpp), the run around it (pacing,
// recording, the emulators' clock), and runScenario / checkRunnable.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>

#include "hil/engine/bench.hpp"
#include "hil/runtime/pacer.hpp"
#include "hil/util/text.hpp"

namespace hil::engine {

namespace fs = std::filesystem;

TimeNs toNs(double s) noexcept { return static_cast<TimeNs>(std::llround(s * 1e9)); }

std::string where(const scenario::Scenario& s, const scenario::SourceLocation& at) {
  std::string w = s.file.string();
  if (at.line > 0) w += ":" + std::to_string(at.line) + ":" + std::to_string(at.column);
  return w + ": ";
}

void Bench::applyHuman(TimeNs now) noexcept {
  const double t = static_cast<double>(now) * 1e-9;
  for (Side side : scenario::kSides) {
    ModelledHuman* h = human_[idx(side)].get();
    ArmSlot* op = slot(Station::kOperator, side);
    if (!h || !op) continue;
    sim::World& world = *op->world;
    const Isometry3d X_WH = world.pose(op->hand_body);
    const Isometry3d X_SH = op->X_WS.inverse() * X_WH;
    const Eigen::Matrix3d R_SW = op->X_WS.linear().transpose();
    const Vector3d S_v = R_SW * world.velocity(op->hand_body);
    // Angular velocity from the last two poses: the world reports linear velocity only.
    const Vector3d W_omega = controllers::rotationVector(
                                 X_WH.linear() * human_last_X_WH_[idx(side)].linear().transpose()) /
                             sim::kStepS;
    human_last_X_WH_[idx(side)] = X_WH;
    const HumanTarget target = h->sample(t);
    human_target_[idx(side)] = target;
    OperatorSideStation* station = operator_[idx(side)].get();
    if (station && station->config().vr_controller) {
      // Mode 3: the hand carries the controller along its target (no arm to pull, no glove to
      // flex); the tracker reports that pose in the side's frame R.
      controllers::VrControllerInput in;
      in.X_RC = op->X_WR.inverse() * op->X_WS * target.X_SH_d;
      in.trigger = h->triggerHeld(t);
      in.button = h->buttonHeld(t);
      station->setVrInput(in);
      human_wrench_[idx(side)] = HumanWrench{};
      continue;
    }
    const HumanWrench w = h->wrench(target, X_SH, S_v, R_SW * W_omega);
    if (op->worn_glove) op->worn_glove->setHumanFlexion(target.flexion);
    human_wrench_[idx(side)] = w;
    world.applyExternalForce(op->hand_body, op->X_WS.linear() * w.S_f, X_WH.translation());
    world.applyExternalTorque(op->hand_body, op->X_WS.linear() * w.S_m);
  }
}

void Bench::cycle(TimeNs now) noexcept {
  const double t = static_cast<double>(now) * 1e-9;
  for (EventState& e : events_) {
    if (e.fired) continue;
    if (e.event->at && t >= *e.event->at - 0.5e-3) fire(e, now);
    if (e.edge_seen && now >= e.fire_at) fire(e, now);
  }
  applyActions(now);
  applyHuman(now);

  for (Side side : scenario::kSides) {
    OperatorSideStation* op = operator_[idx(side)].get();
    ArmSlot* s = slot(Station::kOperator, side);
    if (!op || now < s->stalled_until.load(std::memory_order_relaxed)) continue;
    const std::optional<link::DownMessage> down = down_[idx(side)]->receive(now);
    if (down) link_latency_[0][idx(side)] = static_cast<double>(now - down->sent) * 1e-9;
    if (op->step(now, down, up_msg_[idx(side)])) up_[idx(side)]->send(now, up_msg_[idx(side)]);
  }
  for (Side side : scenario::kSides) {
    AvatarSideStation* av = avatar_[idx(side)].get();
    ArmSlot* s = slot(Station::kAvatar, side);
    if (!av || now < s->stalled_until.load(std::memory_order_relaxed)) continue;
    const std::optional<link::UpMessage> up = up_[idx(side)]->receive(now);
    if (up) link_latency_[1][idx(side)] = static_cast<double>(now - up->sent) * 1e-9;
    if (av->step(now, up, down_msg_[idx(side)])) down_[idx(side)]->send(now, down_msg_[idx(side)]);
  }
  updateSignals(now);
  checkConditions(now);
  observe(now);
}

void Bench::stepWorlds() noexcept {
  // The stations' worlds share nothing, so the order only has to be fixed (determinism): the
  // order they were built in, operator first.
  if (only_world_) {
    only_world_->step();  // a station run: the peer's world is the peer process's
    return;
  }
  for (const auto& w : worlds_) w->step();
}

bool conditionHolds(const SignalBus& bus, SignalId signal,
                    const scenario::SignalCondition& c) noexcept {
  const double v = bus.component(signal, c.component);
  return !std::isnan(v) &&
         (c.comparison == scenario::SignalCondition::Comparison::kAbove ? v > c.threshold
                                                                        : v < c.threshold);
}

void Bench::checkConditions(TimeNs now) noexcept {
  for (EventState& e : events_) {
    if (e.fired || e.edge_seen || !e.event->when) continue;
    const bool holds = conditionHolds(bus_, e.signal, *e.event->when);
    if (holds && !e.was_true) {
      e.edge_seen = true;
      e.fire_at = now + toNs(e.event->delay);
      if (e.event->delay <= 0.0) fire(e, now);
    }
    e.was_true = holds;
  }
}

std::vector<CriterionResult> Bench::finish(bool completed) {
  std::vector<CriterionResult> out;
  for (auto& c : criteria_) out.push_back(c->finish(threaded_ ? sup_obs_ : obs_, completed));
  if (threaded_ && !device_watch_.empty()) out.push_back(devicesAnswered());
  return out;
}

void Bench::openRecording(const RunOptions& options, ScenarioResult& result) {
  if (options.record_dir.empty()) return;
  fs::create_directories(options.record_dir);
  const std::string path = (fs::path(options.record_dir) / (sc_.name + ".mcap")).string();
  // 4 MiB chunks (about 0.5 s of a bimanual run): the summary keeps one index entry per
  // chunk until the file is closed, so bigger chunks keep a 10-minute run's memory within a
  // few percent of a 20 s one's; a crash loses at most the last chunk.
  record::RecorderOptions recorder_options;
  recorder_options.mcap.chunk_size = std::size_t{4} << 20U;
  recorder_ = record::Recorder::toFile(path, recorder_options);
  for (std::size_t i = 0; i < bus_.size(); ++i) {
    const scenario::SignalInfo& info = bus_.info(SignalId{static_cast<int>(i)});
    record_handles_.push_back(
        recorder_->addSignal(info.name, info.size, info.unit, info.description));
  }
  openScene(options);
  result.recording = path;
}

void Bench::closeRecording(ScenarioResult& result) {
  if (!recorder_) return;
  if (!std::isnan(recording_failed_at_)) {
    // Nothing more goes to a file that refused a write; what reached it stays readable to its
    // last complete chunk (the writer flushes each chunk whole).
    result.recording_error =
        "the recording stopped at t = " + util::fixedNumber(recording_failed_at_, 3) +
        " s: " + (recorder_->error().empty() && scene_ ? scene_->error() : recorder_->error());
    recorder_->abandon();
    return;
  }
  if (!recorder_->close()) result.recording_error = "closing the recording: " + recorder_->error();
}

void Bench::resolveEmulatorFaults(const RunOptions& options) {
  // Emulator faults (tests): resolved to the emulators of this run before it starts.
  for (const RunOptions::EmulatorFault& f : options.emulator_faults) {
    PendingFault p{nullptr, f.kind, toNs(f.at_s), false};
    for (const auto& sp : slots_) {
      if (!sp) continue;
      const std::string prefix =
          std::string(scenario::toString(sp->station)) + "/" + scenario::toString(sp->side) + "/";
      if (f.device == prefix + "arm") p.emulator = sp->real_arm.emulator.get();
      if (f.device == prefix + "ft") p.emulator = sp->real_ft.emulator.get();
      if (f.device == prefix + "hand") p.emulator = sp->real_hand.emulator.get();
      if (f.device == prefix + "glove") p.emulator = sp->real_glove.emulator.get();
    }
    if (!p.emulator) {
      throw SetupError("emulator fault: '" + f.device + "' is not emulated in this run");
    }
    pending_faults_.push_back(p);
  }
}

void Bench::applyEmulatorFaults(TimeNs now) noexcept {
  for (PendingFault& f : pending_faults_) {
    if (f.done || now < f.at) continue;
    f.done = true;
    try {
      if (f.kind == RunOptions::EmulatorFault::Kind::kSilent) {
        f.emulator->setSilent(true);
      } else {
        f.emulator->stop();
      }
    } catch (...) {
      // A test's fault that cannot be applied shows in the criteria it was meant to trip.
    }
  }
}

void Bench::run(const RunOptions& options, ScenarioResult& result) {
  openRecording(options, result);
  observer_ = options.observer;
  if (observer_) observer_->onStart(sc_, view_, bus_);
  const std::uint64_t ticks = static_cast<std::uint64_t>(std::llround(sc_.duration * 1000.0));
  std::unique_ptr<runtime::Pacer> pacer;
  if (options.realtime > 0.0) {
    pacer = std::make_unique<runtime::Pacer>(kCycleNs, options.realtime);
    pacer->start();
  }
  resolveEmulatorFaults(options);
  // The emulators' clock follows the simulation from here on; records and states of t = 0 go
  // out before the first cycle reads them.
  const bool emulated = !emulators_.empty();
  emulators_.startRun();
  if (emulated) emulators_.pump(worldTime());
  for (std::uint64_t k = 0; k < ticks; ++k) {
    if (options.stop && options.stop()) {
      result.error =
          "interrupted by a signal at t = " + std::to_string(static_cast<double>(k) * 1e-3) + " s";
      break;
    }
    if (pacer) (void)pacer->waitNext();
    const TimeNs now = worldTime();
    applyEmulatorFaults(now);
    cycle(now);
    applyDeviceSettings();
    if (observer_) observer_->onCycle(static_cast<double>(now) * 1e-9, bus_);
    record(k, now, bus_);
    if (scene_ && k % scene_period_ == 0) {
      view_.samplePoses(scene_sample_);
      recordScene(now, scene_sample_);
    }
    if (emulated) emulators_.pumpCommands(now);  // the cycle's commands reach the sim devices
    stepWorlds();
    if (emulated) emulators_.pump(worldTime());  // the new instant's records and states
    result.simulated_s = static_cast<double>(k + 1) * 1e-3;
    if (options.progress && (k + 1) % 1000 == 0) options.progress(result.simulated_s);
  }
  if (pacer) {
    const runtime::JitterStats& j = pacer->stats();
    result.figures.push_back({"pacing_max_late", static_cast<double>(j.max_late) * 1e-9, "s"});
    result.figures.push_back({"pacing_rms_late", j.rmsLate() * 1e-9, "s"});
    result.figures.push_back({"pacing_overruns", static_cast<double>(j.overruns), "cycles"});
  }
  closeRecording(result);
  wireFigures(result);
  linkFigures(result);
}

void Bench::linkFigures(ScenarioResult& result) const {
  for (Side side : scenario::kSides) {
    const auto& u = up_[idx(side)]->counters();
    const auto& d = down_[idx(side)]->counters();
    const std::string sd = scenario::toString(side);
    result.figures.push_back(
        {"link_up_" + sd + "_delivered", static_cast<double>(u.delivered), "messages"});
    result.figures.push_back(
        {"link_down_" + sd + "_delivered", static_cast<double>(d.delivered), "messages"});
  }
}

namespace {

/// Real-time runs: fault actions on a device of a self-clocked arm's side would be applied by the
/// world loop while the arm's loop reads that device; not supported yet (a person pulls the
/// cable of a real device; emulator faults reach the wire instead). "" or why.
std::string realtimeActionProblem(const scenario::Scenario& s) {
  for (const scenario::Event& e : s.events) {
    const scenario::DeviceRef* ref = nullptr;
    if (const auto* a = std::get_if<scenario::SensorFaultAction>(&e.action)) ref = &a->sensor;
    if (const auto* a = std::get_if<scenario::DeviceFaultAction>(&e.action)) ref = &a->device;
    if (ref && isSelfClockedArm(s, ref->station, ref->side)) {
      return where(s, e.where) + "event '" + e.id +
             "': fault actions on the devices of a self-clocked arm's side are not supported in " +
             "real-time runs yet (the arm's own loop reads them)";
    }
  }
  // A simulated glove is stepped by the world loop; a self-clocked operator arm's station would
  // read it from the arm's own thread (ThreadSanitizer found the race). A real glove's driver
  // hands its samples across threads itself.
  for (const scenario::Side side : scenario::kSides) {
    if (!isSelfClockedArm(s, scenario::Station::kOperator, side)) continue;
    const scenario::DeviceBinding& g =
        s.stations.binding(scenario::Station::kOperator, side, devices::DeviceKind::kGlove);
    if (!g.simulated()) continue;
    return where(s, g.where) + "stations: operator: gloves: " + scenario::toString(side) +
           ": a simulated glove on a self-clocked arm's side is not supported in real-time runs "
           "(the world loop steps it while the arm's own loop would read it): give that side a "
           "real glove (senseglove://...) or none";
  }
  return "";
}

}  // namespace

ScenarioResult runScenario(const scenario::Scenario& scenario, const RunOptions& options) {
  ScenarioResult result;
  result.name = scenario.name;
  result.file = scenario.file.string();
  result.seed = options.seed.value_or(scenario.seed);
  result.duration_s = scenario.duration;
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<Bench> bench;
  try {
    if (Bench::needsRealtime(scenario, options)) {
      if (const std::string why = realtimeActionProblem(scenario); !why.empty()) {
        throw SetupError(why);
      }
    }
    if (scenario.link.transport == scenario::LinkTransport::kUdp && !options.station) {
      throw SetupError(where(scenario, scenario.link.transport_where) +
                       "link: transport: udp runs the stations as two processes: hil run starts "
                       "them (hil/cli/two_stations.hpp); the engine alone runs one station");
    }
    bench = std::make_unique<Bench>(scenario, result.seed, BenchMode::kRun, options.emulate,
                                    options.world_layout);
    if (Bench::needsRealtime(scenario, options)) {
      bench->runRealtime(options, result);
    } else {
      bench->run(options, result);
    }
    result.completed = result.error.empty();
  } catch (const std::exception& e) {
    result.error = e.what();
  }
  if (bench) result.criteria = bench->finish(result.completed);
  result.negative_control = scenario.has_expect;
  for (CriterionResult& c : result.criteria) {
    c.expect_fail = std::find(scenario.expect_fail.begin(), scenario.expect_fail.end(), c.id) !=
                    scenario.expect_fail.end();
  }
  if (bench && !bench->observerError().empty()) {
    result.figures.push_back({"observer failed: " + bench->observerError(), 0.0, ""});
  } else if (bench && options.observer) {
    try {
      options.observer->onFinish(result);
    } catch (const std::exception& e) {
      result.figures.push_back({std::string("observer failed: ") + e.what(), 0.0, ""});
    }
  }
  if (!result.completed) {
    for (CriterionResult& c : result.criteria) {
      if (c.passed) continue;
      c.actual += " (the run broke off)";
    }
  }
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (result.simulated_s > 0.0 && result.wall_s > 0.0) {
    result.figures.insert(result.figures.begin(),
                          Figure{"realtime_factor", result.simulated_s / result.wall_s, "x"});
  }
  return result;
}

std::string simulatedCalibrationProblem(const scenario::Scenario& scenario,
                                        const RunOptions& options) {
  if (options.emulate) return {};  // an emulated sensor is the simulated one
  for (const scenario::Station station : scenario::kStations) {
    const scenario::StationDevices& devices = scenario.stations.of(station);
    for (const scenario::Side side : scenario::kSides) {
      const auto i = static_cast<std::size_t>(side);
      const scenario::DeviceBinding& ft = devices.ft[i];
      const auto& cal = devices.ft_calibration[i];
      if (ft.kind != scenario::DeviceBinding::Kind::kReal || !cal || !cal->simulated) continue;
      return where(scenario, cal->where) + "calibration: " + scenario::toString(station) + ": " +
             scenario::toString(side) + ": " + cal->file.filename().string() +
             " was measured on a simulated sensor (measured_on: simulation), and " + ft.uri +
             " is a real one: run `hil calibrate-ft --arm <its arm's URI> --ft " + ft.uri +
             " --out FILE` and name that file (with --emulate the sensor is simulated and the "
             "file fits)";
    }
  }
  return {};
}

void checkRunnable(const scenario::Scenario& scenario, const RunOptions& options) {
  if (Bench::needsRealtime(scenario, options)) {
    if (const std::string why = realtimeActionProblem(scenario); !why.empty()) {
      throw SetupError(why);
    }
  }
  if (options.rt.enabled && options.rt.enforce) {
    if (const std::string why = runtime::probeRealtime(options.rt); !why.empty()) {
      throw SetupError(scenario.file.string() + ": --rt=enforce: no real-time scheduling: " + why);
    }
  }
  if (Bench::needsRealtime(scenario, options) && options.realtime > 0.0 &&
      options.realtime != 1.0) {
    throw SetupError(
        scenario.file.string() + ": this scenario has real devices (or a self-clocked " +
        "arm), which run in real time only: --realtime=" + std::to_string(options.realtime) +
        " is not 1");
  }
  try {
    Bench bench(scenario, options.seed.value_or(scenario.seed), BenchMode::kCheck, options.emulate);
  } catch (const SetupError&) {
    throw;
  } catch (const std::exception& e) {
    throw SetupError(scenario.file.string() + ": " + e.what());
  }
  if (const std::string why = simulatedCalibrationProblem(scenario, options); !why.empty()) {
    throw SetupError(why);
  }
}

}  // namespace hil::engine
