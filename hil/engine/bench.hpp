// The bench a scenario describes, private to the engine: what it is made of (ArmSlot per arm,
// both stations, the link, the modelled human, the signals, events and criteria) and the two
// halves of its life, each in its own files:
//
//   construction  bench_build.cpp (world, stations, events, criteria) and bench_devices.cpp (one
//                 slot's devices: simulated ones from the world, real ones from the device
//                 registry, hil/devices/registry.hpp)
//   the loop      engine.cpp (cycle and run), actions.cpp (one function per scenario action),
//                 bench_signals.cpp (the signal bus: handles, values, what criteria observe)
//
// The engine talks to devices only through the driver interfaces (drivers/arm.hpp, ...): a
// simulated device is one more implementation, known by type only where the world must be told
// something no driver interface carries (the modelled human's flexion of a simulated glove).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "controllers/pose_math.hpp"
#include "controllers/types.hpp"
#include "controllers/urdf_to_kdl.hpp"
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
#include "hil/record/recorder.hpp"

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
};

struct LinkSignals {
  SignalId delay, outage, sent, delivered, lost;
};

/// One arm slot of the bench: its devices and what the criteria need to know about it.
struct ArmSlot {
  Station station{Station::kAvatar};
  Side side{Side::kRight};
  std::string prefix;  // "right_"
  std::string scope;   // "avatar/"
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
  // Real devices from the registry (each with its emulator and simulated twin under --emulate).
  devices::DeviceInstance real_arm, real_ft, real_hand, real_glove;
  // Fault injection around whichever device the slot has (declared last: destroyed first).
  std::unique_ptr<FaultState> arm_faults, ft_faults, hand_faults, glove_faults;
  std::unique_ptr<FaultyArm> arm;
  std::unique_ptr<FaultyFtSensor> ft;
  std::unique_ptr<FaultyHand> hand;
  std::unique_ptr<FaultyGlove> glove;

  TimeNs stalled_until{0};
  SideSignals sig;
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
  sim::BodyId body;
  Isometry3d X_start{Isometry3d::Identity()};
  bool restore_pending{false};
};

/// kCheck: build without opening any real device or starting an emulator (checkRunnable).
enum class BenchMode : std::uint8_t { kRun, kCheck };

class Bench final : public Resolver {
 public:
  Bench(const scenario::Scenario& s, std::uint64_t seed, BenchMode mode, bool emulate);
  ~Bench() override;

  void run(const RunOptions& options, ScenarioResult& result);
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

  // --- the loop (engine.cpp, actions.cpp, bench_signals.cpp) -----------------------------------
  void cycle(TimeNs now) noexcept;
  void fire(EventState& e, TimeNs now) noexcept;
  void applyActions(TimeNs now) noexcept;
  void applyHuman(TimeNs now) noexcept;
  /// After a cycle, off its time budget: what a driver interface documents as blocking.
  void applyDeviceSettings() noexcept;
  void updateSignals(TimeNs now) noexcept;
  void checkConditions(TimeNs now) noexcept;
  void observe(TimeNs now) noexcept;
  void record(std::uint64_t tick, TimeNs now) noexcept;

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
  sim::WorldDescription world_desc_;
  std::unique_ptr<sim::World> world_;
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

  SignalBus bus_;
  std::vector<record::SignalHandle> record_handles_;
  std::vector<std::uint64_t> record_period_;
  std::unique_ptr<record::Recorder> recorder_;
  LinkSignals link_up_sig_, link_down_sig_;

  std::vector<EventState> events_;
  EventTimes event_times_;
  std::vector<std::unique_ptr<CriterionEvaluator>> criteria_;
  std::vector<std::string> object_names_;
  std::vector<sim::BodyId> object_ids_;
  Observation obs_;
  RunObserver* observer_{nullptr};
};

}  // namespace hil::engine
