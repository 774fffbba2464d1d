// The bench a scenario describes, private to the engine: what it is made of (ArmSlot per arm,
// both stations, the link, the modelled human, the signals, events and criteria) and the two
// halves of its life, each in its own files:
//
//   construction  bench_build.cpp (a world per station, stations, events, criteria) and
//                 bench_devices.cpp (one slot's devices: simulated ones from its station's
//                 world, real ones from the device registry, hil/devices/registry.hpp)
//   the loop      engine.cpp (cycle and run), actions.cpp (one function per scenario action),
//                 bench_signals.cpp (the signal bus: handles, values, what criteria observe)
//
// The engine talks to devices only through the driver interfaces (drivers/arm.hpp, ...): a
// simulated device is one more implementation, known by type only where the world must be told
// something no driver interface carries (the modelled human's flexion of a simulated glove).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "controllers/pose_math.hpp"
#include "controllers/types.hpp"
#include "controllers/urdf_to_kdl.hpp"
#include "drivers/sim/kinematic_arm.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/registry.hpp"
#include "hil/engine/criteria.hpp"
#include "hil/engine/engine.hpp"
#include "hil/engine/faults.hpp"
#include "hil/engine/human.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/engine/stations.hpp"
#include "hil/link/in_process_link.hpp"
#include "hil/link/udp_endpoint.hpp"
#include "hil/record/recorder.hpp"
#include "hil/record/scene.hpp"
#include "hil/runtime/loop_stats.hpp"
#include "hil/runtime/spsc_queue.hpp"
#include "hil/runtime/triple_buffer.hpp"

namespace hil::engine {

using controllers::Isometry3d;
using controllers::Vector3d;
using controllers::Vector6d;
using controllers::Vector7d;
using scenario::DeviceBinding;
using scenario::DeviceKind;
using scenario::Side;
using scenario::Station;

inline constexpr TimeNs kCycleNs = sim::kStepNs;

[[nodiscard]] inline std::size_t idx(Side side) noexcept { return static_cast<std::size_t>(side); }
/// Whether the scenario's arm on that side is a real self-clocked one (fci://): it runs on its
/// own loop thread in a real-time run.
[[nodiscard]] bool isSelfClockedArm(const scenario::Scenario& s, Station station, Side side);
/// Whether a `when:` condition holds for the bus's current value (NaN: not produced, never).
[[nodiscard]] bool conditionHolds(const SignalBus& bus, SignalId signal,
                                  const scenario::SignalCondition& c) noexcept;
[[nodiscard]] TimeNs toNs(double s) noexcept;
/// "file:line:column: " of a scenario position (just "file: " where it has none).
[[nodiscard]] std::string where(const scenario::Scenario& s, const scenario::SourceLocation& at);

/// Rng stream ids: one consumer each, so adding one never shifts another's draws.
enum StreamId : std::uint64_t {
  kStreamLinkUp = 10,    // + side
  kStreamLinkDown = 20,  // + side
  kStreamFtSensor = 30,  // + station * 2 + side
  kStreamFaults = 40,    // + device index
  kStreamHand = 60,      // + station * 2 + side
  kStreamGlove = 70,     // + station * 2 + side
};

/// The signals of one side of one station, by handle (invalid where the run has none).
struct SideSignals {
  SignalId q, dq, tau_J, tau_c, tau_ext, mode, palm_pose, palm_pose_d, controller_mode;
  SignalId wrench, wrench_raw;
  SignalId hand_position, hand_position_c, hand_current;
  SignalId glove_angle, glove_flexion, glove_brake, glove_brake_engaged;
  SignalId human_force, human_torque, human_target, human_flexion;
  // The controllers' terms (ctrl/*): operator eq. tau_o, avatar eq. tau_a.
  SignalId op_tau_cmd, op_tau_h, op_tau_lo, op_tau_la, op_tau_no, op_tau_co, op_alpha,
      op_q_avatar_pred, op_q_avatar;
  SignalId av_tau_cmd, av_tau_init, av_tau_na, av_tau_ca, av_state;
};

struct LinkSignals {
  SignalId delay, latency, outage, sent, delivered, lost;
};

/// What a self-clocked slot's loop publishes after each of its cycles for the world loop's
/// signals and observation (realtime.cpp): its station's cycle and the controller outputs
/// the signals show.
struct SlotSnapshot {
  OperatorCycle op;
  Vector6d H_F_human{Vector6d::Zero()};
  AvatarCycle av;
  controllers::AvatarArmMode av_mode{controllers::AvatarArmMode::kHold};
  bool valid{false};  ///< at least one cycle ran
  /// The largest change between two consecutive written torques, per device cycle, so far
  /// [Nm/s] (within_limits' torque rate, measured where every cycle is seen).
  std::array<double, 7> max_torque_rate{};
};

/// within_limits' torque rate measured by the loop that steps a station, every cycle: in a
/// real-time run the criteria see sampled frames, and two commands a frame apart may be two
/// cycles apart (ArmObservation::rate_by_loop).
struct TorqueRateTracker {
  std::array<double, 7> tau_last{};  ///< the last written torque [Nm]
  bool had_last{false};
  std::array<double, 7> max_rate{};  ///< the largest change per 1 ms so far [Nm/s]
  void track(bool wrote, const std::array<double, 7>& tau) noexcept;
};

/// A link message with the time its sender stamped it (the sender's loop clock) [ns].
template <typename Message>
struct Envelope {
  TimeNs sent{0};
  Message message;
};

class Bench;
struct ArmSlot;

/// A body and the station world it is in (a world per station: a BodyId means something in
/// its own world only).
struct WorldBody {
  sim::World* world{nullptr};
  sim::BodyId id;
};

/// The loop of one self-clocked arm in a real-time run (realtime.cpp): the arm's driver calls
/// onCycle once per device cycle on the arm's own thread, and the slot's station steps there,
/// inside the device's callback, as the paper's per-arm 1 kHz loops do. Everything it shares
/// with the world loop crosses in the lock-free buffers below.
class SelfClockedLoop final : public drivers::CycleSink {
 public:
  SelfClockedLoop(Bench& bench, ArmSlot& slot, TimeNs t0) noexcept
      : bench_(bench), slot_(slot), t0_(t0) {}
  void onCycle(TimeNs device_now, TimeNs dt) noexcept override;
  [[nodiscard]] TimeNs t0() const noexcept { return t0_; }

  // Links: the world loop serves both directions (its InProcessLinks, its 1 ms grid); this
  // loop takes what was delivered to it and hands over what it sends.
  runtime::SpscQueue<Envelope<link::UpMessage>, 64> up_in, up_out;
  runtime::SpscQueue<Envelope<link::DownMessage>, 64> down_in, down_out;
  runtime::TripleBuffer<SlotSnapshot> snapshot;
  runtime::LoopStats stats;      ///< this loop's own (read after it has stopped)
  std::uint64_t outbox_full{0};  ///< messages this loop could not hand over (its thread's)
  std::uint64_t inbox_full{0};   ///< messages the world loop could not deliver (the world's)
  std::thread thread;
  std::string error;  ///< what ended runSelfClocked by an exception (read after join)

 private:
  Bench& bench_;
  ArmSlot& slot_;
  TimeNs t0_;              // bench clock origin on CLOCK_MONOTONIC [ns]
  TimeNs offset_min_{-1};  // min over cycles of (wall - device time): the grid [ns]
  TorqueRateTracker rate_;
};

/// One arm slot of the bench: its devices and what the criteria need to know about it.
struct ArmSlot {
  Station station{Station::kAvatar};
  Side side{Side::kRight};
  std::string prefix;          // "right_"
  std::string scope;           // "avatar/"
  sim::World* world{nullptr};  // its station's world, which holds arm_id and hand_body
  sim::ArmId arm_id;
  sim::BodyId hand_body;                    // the palm frame (hand_frame)
  Isometry3d X_WS{Isometry3d::Identity()};  // station frame S in the world
  Isometry3d X_WR{Isometry3d::Identity()};  // the side's reference frame R in the world
  Isometry3d X_WO{Isometry3d::Identity()};  // arm base
  controllers::JointLimits limits;
  controllers::CollisionThresholds thresholds;
  /// A collision_thresholds action's new thresholds, applied after the cycle that fired it:
  /// setCollisionBehavior blocks on a real arm, so it is never called inside a loop step.
  std::optional<controllers::CollisionThresholds> pending_thresholds;
  // The arm's model (chain base -> EE), built once: its controllers share it, each with its data.
  std::shared_ptr<const controllers::ArmModel> model;

  // Simulated devices (the world's own).
  std::unique_ptr<sim::SimArm> sim_arm;
  std::unique_ptr<sim::SimFtSensor> sim_ft;
  std::unique_ptr<sim::SimHand> sim_hand;
  std::unique_ptr<sim::SimGlove> sim_glove;
  sim::SimGlove* worn_glove{nullptr};  // the simulated glove the modelled person's hand flexes:
                                       // sim_glove, or an emulated glove's twin
  // A real arm's body in the world, following its measured joints (none for a simulated arm or
  // an emulated one, whose twin is in the world).
  std::unique_ptr<sim::KinematicArm> kinematic;
  // Real devices from the registry (each with its emulator and simulated twin under --emulate).
  devices::DeviceInstance real_arm, real_ft, real_hand, real_glove;
  // Fault injection around whichever device the slot has (declared last: destroyed first).
  std::unique_ptr<FaultState> arm_faults, ft_faults, hand_faults, glove_faults;
  std::unique_ptr<FaultyArm> arm;
  std::unique_ptr<FaultyFtSensor> ft;
  std::unique_ptr<FaultyHand> hand;
  std::unique_ptr<FaultyGlove> glove;

  /// Until when a controller_stall keeps this slot's loop from stepping [ns]. Atomic: in a
  /// real-time run the world loop sets it and a self-clocked arm's loop reads it.
  std::atomic<TimeNs> stalled_until{0};
  SideSignals sig;
  /// Real-time runs, self-clocked arms only: the arm's own loop (else null).
  std::unique_ptr<SelfClockedLoop> loop;
  /// Real-time runs, the other arms: their torque rate, tracked by the world loop.
  TorqueRateTracker world_rate;
  /// Real-time runs, self-clocked arms: world cycles since the arm's loop last published (its
  /// device stopped delivering states, or the loop ended).
  std::uint32_t loop_silent_cycles{0};
};

/// An event's state during the run.
struct EventState {
  const scenario::Event* event{nullptr};
  bool fired{false};
  bool edge_seen{false};  // condition: the rising edge happened (firing may be delayed)
  bool was_true{false};
  TimeNs fire_at{0};
  TimeNs end_at{0};  // for actions with a duration
  SignalId signal;   // condition's signal
  // push: the body; move: start pose; link change: the parameters to restore
  WorldBody body;
  Isometry3d X_start{Isometry3d::Identity()};
  bool restore_pending{false};
};

/// kCheck: build without opening any real device or starting an emulator (checkRunnable).
enum class BenchMode : std::uint8_t { kRun, kCheck };

/// What the world loop hands the supervisor after each cycle of a real-time run: the signal
/// bus's values, what the criteria observe, and when the events fired.
struct Frame {
  std::uint64_t tick{0};
  TimeNs now{0};
  std::vector<double> values;
  Observation obs;
  std::vector<double> fired, ends;
  sim::PoseSample poses;  ///< sampled only when an observer draws the world (a report)
};

class Bench final : public Resolver {
 public:
  Bench(const scenario::Scenario& s, std::uint64_t seed, BenchMode mode, bool emulate,
        RunOptions::WorldLayout layout = RunOptions::WorldLayout::kPerStation);
  ~Bench() override;

  void run(const RunOptions& options, ScenarioResult& result);
  /// Whether this bench runs on the real-time runtime (realtime.cpp): it has a real device
  /// (not emulated), or it runs emulated devices under --realtime.
  [[nodiscard]] static bool needsRealtime(const scenario::Scenario& s, const RunOptions& o);
  void runRealtime(const RunOptions& options, ScenarioResult& result);
  [[nodiscard]] bool threaded() const noexcept { return threaded_; }
  /// Why the observer was dropped during a real-time run ("" if it was not).
  [[nodiscard]] const std::string& observerError() const noexcept { return observer_error_; }
  [[nodiscard]] std::vector<CriterionResult> finish(bool completed);

  // Resolver
  std::size_t object(const std::string& name) override;
  [[nodiscard]] SignalId signal(const std::string& name) const override { return bus_.find(name); }
  [[nodiscard]] bool armPresent(std::size_t index) const override {
    return slots_[index] != nullptr;
  }

 private:
  // --- construction (bench_build.cpp, bench_devices.cpp) ---------------------------------------
  void build();
  void buildWorld();
  /// The world of a station's bodies (null: the world file has nothing of that station).
  [[nodiscard]] sim::World* worldOf(Station station) const noexcept {
    return world_of_[static_cast<std::size_t>(station)];
  }
  /// A body by name in whichever world has it (push bodies, objects); world null if none.
  [[nodiscard]] WorldBody findBody(const std::string& name) const noexcept;
  void buildSlot(Station station, Side side);
  void buildArm(ArmSlot& s, const std::string& base, const urdf::ModelInterface& urdf);
  void buildFtSensor(ArmSlot& s, const std::string& base);
  void buildHand(ArmSlot& s, const std::string& base);
  void buildGlove(ArmSlot& s);
  void startDevices(ArmSlot& s);
  void buildStations();
  /// The wrist sensor's calibration for the side's station (the scenario's file, or the URDF's
  /// load with zero bias); with a file, the calibrated load also goes to the arm (setLoad).
  [[nodiscard]] controllers::FtCalibration wristCalibration(ArmSlot& s, const sim::ArmInfo& info);
  void buildSignals();
  void buildEvents();
  void buildCriteria();
  void shutdownDevices() noexcept;
  /// What a registry factory needs for this slot's device of `kind`.
  [[nodiscard]] devices::DeviceContext deviceContext(const ArmSlot& s, DeviceKind kind,
                                                     const std::string& uri);
  /// The registry's driver for a real binding (with --emulate, against its emulator).
  [[nodiscard]] devices::DeviceInstance makeReal(DeviceKind kind, const DeviceBinding& binding,
                                                 const devices::DeviceContext& context) const;
  /// Configures and activates a real driver; behind an emulator, while the emulators are pumped.
  void openReal(drivers::Device& device, bool emulated);
  void wireFigures(ScenarioResult& result) const;
  void linkFigures(ScenarioResult& result) const;

  // --- the real-time runtime (realtime.cpp) ---------------------------------------------------
  friend class SelfClockedLoop;
  void worldLoop(const RunOptions& options, std::uint64_t ticks) noexcept;
  void threadedCycle(TimeNs now) noexcept;
  /// The end of a threaded cycle: kinematic arms follow their loops, signals, observation.
  void finishThreadedCycle(TimeNs now) noexcept;
  void publishFrame(std::uint64_t tick, TimeNs now) noexcept;
  void superviseFrame(const Frame& f) noexcept;
  void observeFrame(const Frame& f) noexcept;
  void realtimeFigures(ScenarioResult& result) const;

  // --- one station over UDP, `hil station` (station_link.cpp) ---------------------------------
  /// Opens the endpoint of RunOptions::station, impaired as the scenario's link says.
  void openStationLink(const RunOptions::StationRun& station);
  /// Real-time. The link part of threadedCycle for a station run: the own station's sides step
  /// against the UDP endpoint; the peer's sides are not stepped.
  void stationLinkCycle(TimeNs now) noexcept;
  /// The endpoint's impairments follow the in-process links' parameters and outages (after a
  /// link action changed them). Real-time.
  void syncStationImpairment() noexcept;
  void stationFigures(ScenarioResult& result) const;

  // --- the loop (engine.cpp, actions.cpp, bench_signals.cpp) -----------------------------------
  void cycle(TimeNs now) noexcept;
  /// One 1 ms step of every world, in a fixed order: the operator station's, then the avatar's
  /// (one world, once, under WorldLayout::kShared). Real-time.
  void stepWorlds() noexcept;
  /// Simulated time [ns]: every world's (they step together).
  [[nodiscard]] TimeNs worldTime() const noexcept {
    return only_world_ ? only_world_->time() : worlds_.front()->time();
  }
  /// The station cycle a slot's signals and observation come from: the station's own, or in a
  /// real-time run for a self-clocked slot, the newest its loop published.
  [[nodiscard]] const OperatorCycle& opCycle(const ArmSlot& s) const noexcept;
  [[nodiscard]] const AvatarCycle& avCycle(const ArmSlot& s) const noexcept;
  [[nodiscard]] Vector6d opHumanWrench(const ArmSlot& s) const noexcept;
  [[nodiscard]] controllers::AvatarArmMode avMode(const ArmSlot& s) const noexcept;
  /// A self-clocked arm's loop has not run for 20 world cycles, outside an error recovery.
  [[nodiscard]] bool loopSilent(const ArmSlot& s) const noexcept;
  /// Fills obs_ from this cycle (signals, stations, world) without the criteria seeing it.
  void fillObservation(TimeNs now) noexcept;
  void fire(EventState& e, TimeNs now) noexcept;
  void applyActions(TimeNs now) noexcept;
  void applyHuman(TimeNs now) noexcept;
  /// After a cycle, off its time budget: what a driver interface documents as blocking.
  void applyDeviceSettings() noexcept;
  void updateSignals(TimeNs now) noexcept;
  void checkConditions(TimeNs now) noexcept;
  void observe(TimeNs now) noexcept;
  void record(std::uint64_t tick, TimeNs now, const SignalBus& bus) noexcept;
  void openRecording(const RunOptions& options, ScenarioResult& result);
  void closeRecording(ScenarioResult& result);
  // The scene in the recording (bench_scene.cpp): set up before the run (the URDFs as
  // attachments, the frames, the shapes at t = 0), then posed from a pose sample at the scene
  // rate. Real-time; a failed write stops the recording as a signal's does.
  void openScene(const RunOptions& options);
  void recordScene(TimeNs now, const sim::PoseSample& sample) noexcept;
  /// Real-time runs, supervisor: writes the scene samples the world loop queued.
  void drainScene() noexcept;
  void resolveEmulatorFaults(const RunOptions& options);
  void applyEmulatorFaults(TimeNs now) noexcept;

  // One function per action (actions.cpp): what firing it does.
  void startSpawn(EventState& e, const scenario::SpawnAction& a);
  void startMove(EventState& e);
  void startLinkOutage(const EventState& e, const scenario::LinkOutageAction& a, TimeNs now);
  void startLinkChange(EventState& e, const scenario::LinkChangeAction& a);
  void startSensorFault(const EventState& e, const scenario::SensorFaultAction& a, TimeNs now);
  void startDeviceFault(const EventState& e, const scenario::DeviceFaultAction& a, TimeNs now);
  void startUserStop(const scenario::ArmRef& arm, bool pressed) noexcept;
  void startCollisionThresholds(const scenario::CollisionThresholdsAction& a);
  void startControllerStall(const EventState& e, const scenario::ControllerStallAction& a);
  // ... and what it does while in force.
  void pushStep(const EventState& e, const scenario::PushAction& a);
  void moveStep(EventState& e, const scenario::MoveAction& a, TimeNs now);
  void endLinkChange(EventState& e);

  template <typename F>
  void forArms(const scenario::ArmRef& ref, F&& f) {
    for (auto& slot : slots_) {
      if (!slot) continue;
      if (ref.all || (slot->station == ref.station && slot->side == ref.side)) f(*slot);
    }
  }
  ArmSlot* slot(Station station, Side side) noexcept {
    return slots_[armIndex(station, side)].get();
  }
  [[nodiscard]] FaultState& faultsOf(ArmSlot& s, DeviceKind kind) noexcept;

  const scenario::Scenario& sc_;
  std::uint64_t seed_;
  BenchMode mode_;
  bool emulate_;
  devices::EmulatorSet emulators_;
  RunOptions::WorldLayout layout_;
  sim::WorldDescription world_desc_;  // the whole world file, with the parked spawns
  // A world per station (DESIGN: they never touch), in stepping order (operator, avatar), and
  // each station's; under kShared one world for both. view_ reads them all as one scene.
  std::vector<std::unique_ptr<sim::World>> worlds_;
  std::array<sim::World*, 2> world_of_{};
  sim::WorldView view_;
  std::array<std::unique_ptr<ArmSlot>, 4> slots_;
  std::map<std::string, urdf::ModelInterfaceSharedPtr> urdfs_;  // by path: one parse per file
  std::array<std::unique_ptr<OperatorSideStation>, 2> operator_;
  std::array<std::unique_ptr<AvatarSideStation>, 2> avatar_;
  std::array<std::unique_ptr<ModelledHuman>, 2> human_;
  std::array<HumanWrench, 2> human_wrench_{};
  std::array<HumanTarget, 2> human_target_{};
  std::array<Isometry3d, 2> human_last_X_WH_{Isometry3d::Identity(), Isometry3d::Identity()};
  std::array<std::unique_ptr<link::InProcessLink<link::UpMessage>>, 2> up_;
  std::array<std::unique_ptr<link::InProcessLink<link::DownMessage>>, 2> down_;
  std::array<link::LinkParams, 2> up_params_{}, down_params_{};
  std::array<TimeNs, 2> outage_until_{};  // [up, down]
  std::array<TimeNs, 2> outage_from_{};
  std::array<link::UpMessage, 2> up_msg_{};
  std::array<link::DownMessage, 2> down_msg_{};
  /// One-way latency of the newest message delivered, [down, up][side] [s]; NaN before one.
  std::array<std::array<double, 2>, 2> link_latency_{
      {{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()},
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()}}};
  // A station run (RunOptions::station): its role, its endpoint (one of the two), and the one
  // world it steps (the peer's world is not stepped).
  std::optional<Station> role_;
  std::unique_ptr<link::OperatorEndpoint> op_ep_;
  std::unique_ptr<link::AvatarEndpoint> av_ep_;
  sim::World* only_world_{nullptr};
  TimeNs station_start_late_{0};  ///< [ns] t = 0 after RunOptions::StationRun::start_at

  SignalBus bus_;
  std::vector<record::SignalHandle> record_handles_;
  std::vector<std::uint64_t> record_period_;
  std::unique_ptr<record::Recorder> recorder_;
  // The first write that failed stops the recording (a full disk does not empty itself); the
  // run goes on. NaN: none failed [s].
  double recording_failed_at_{std::numeric_limits<double>::quiet_NaN()};
  std::unique_ptr<record::SceneRecorder> scene_;
  std::uint64_t scene_period_{0};  // [ticks] between scene samples (0: no scene)
  static constexpr TimeNs kSceneStaticPeriodNs = 1'000'000'000;  // static frames, shapes again
  TimeNs scene_static_next_{0};  // [ns] the next scene instant that repeats them
  struct SceneFrame {
    std::size_t object{0};                    // PoseSample::X_WO index
    Isometry3d X_OF{Isometry3d::Identity()};  // the frame in that collision object's frame
  };
  std::vector<SceneFrame> scene_frames_;              // the moving frames, SceneRecorder's order
  std::vector<record::ScenePose> scene_poses_;        // sized once
  std::vector<record::SceneContact> scene_contacts_;  // sized once
  sim::PoseSample scene_sample_;                      // lockstep runs: sampled at the scene rate
  // Real-time runs: the world loop's samples at the scene rate, to the supervisor (realtime.cpp).
  static constexpr std::uint32_t kSceneRing = 8;  // slots: 160 ms of a supervisor's lag at 50 Hz
  std::vector<sim::PoseSample> scene_ring_;
  std::vector<TimeNs> scene_ring_t_;                               // each slot's instant
  runtime::SpscQueue<std::uint32_t, 16> scene_free_, scene_full_;  // slot indices
  std::uint64_t scene_samples_lost_{0};  // world loop: scene ticks without a free slot
  LinkSignals link_up_sig_, link_down_sig_;

  std::vector<EventState> events_;
  EventTimes event_times_;
  std::vector<std::unique_ptr<CriterionEvaluator>> criteria_;
  std::vector<std::string> object_names_;
  std::vector<WorldBody> object_ids_;
  Observation obs_;
  RunObserver* observer_{nullptr};

  // Real-time runs (realtime.cpp). The world loop writes bus_, obs_ and w_times_ and publishes
  // them as a Frame; the supervisor (the calling thread) copies the newest frame into sup_bus_,
  // sup_obs_ and event_times_ (what the criteria were built on) and evaluates there.
  bool threaded_{false};
  TimeNs t0_{0};
  std::unique_ptr<runtime::TripleBuffer<Frame>> frames_;
  runtime::SpscQueue<std::uint32_t, 256> fire_requests_;  // supervisor -> world: event indices
  std::atomic<bool> world_stop_{false};
  std::atomic<bool> world_done_{false};  // the world loop ran every tick
  EventTimes w_times_;
  SignalBus sup_bus_;
  Observation sup_obs_;
  sim::PoseSample sup_poses_;   // what the observer draws from (usePoseSamples)
  bool sample_poses_{false};    // set before the loops start: the world loop samples its poses
  std::string observer_error_;  // the observer threw: it is not called again
  runtime::LoopStats world_stats_, sup_stats_;
  std::uint64_t frames_dropped_{0}, fire_requests_lost_{0};
  std::atomic<int> rt_loops_{0};  // loop threads that got SCHED_FIFO (--rt)
  bool rt_memory_locked_{false};
  std::vector<TimeNs> sup_fire_at_;      // supervisor: a condition's pending fire time (-1 none)
  std::vector<std::uint8_t> sup_state_;  // supervisor: 0 waiting, 1 edge seen, 2 posted
  std::vector<std::uint8_t> sup_was_true_;

  // Tests' emulator faults, resolved before a run (engine.cpp) and applied by the loop that
  // steps the emulators.
  struct PendingFault {
    devices::EmulatorHandle* emulator{nullptr};
    RunOptions::EmulatorFault::Kind kind{};
    TimeNs at{0};
    bool done{false};
  };
  std::vector<PendingFault> pending_faults_;

  // Real-time runs: every real device, watched by the supervisor on the stations' verdicts
  // (Observation::device_ok); reported as the run's `devices-answer` criterion.
  struct DeviceWatch {
    std::size_t slot{0};
    std::size_t kind{0};                                       // Observation::device_ok's index
    std::string name;                                          // "avatar/right/ft"
    double last_ok{std::numeric_limits<double>::quiet_NaN()};  // [s]
    double lost_at{std::numeric_limits<double>::quiet_NaN()};  // [s] first cycle without it
  };
  std::vector<DeviceWatch> device_watch_;
  [[nodiscard]] CriterionResult devicesAnswered() const;
};

}  // namespace hil::engine
