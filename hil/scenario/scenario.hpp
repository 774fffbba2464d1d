// The scenario data model: plain value types for everything a scenario file says (the contract
// is the scenario format of SCENARIOS.md; every key and its unit: scenarios/README.md).
//
// The parser (parser.hpp) fills these and guarantees what it validated: ranges, cross
// references (event ids, signal names), fixtures found. The engine can rely on that and keep
// its own checks to what needs the loaded world (body and object names).
//
// Units: s, m, rad, N, Nm, N/m, Nm/rad; probabilities in [0, 1].
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "hil/devices/device_kind.hpp"

namespace hil::scenario {

using Vec3 = std::array<double, 3>;
using Vec5 = std::array<double, 5>;
using Vec6 = std::array<double, 6>;
using Vec7 = std::array<double, 7>;

/// Where something was written: 1-based line and column, as editors and compilers count.
struct SourceLocation {
  int line{0};
  int column{0};
};

enum class Station : std::uint8_t { kOperator, kAvatar };
enum class Side : std::uint8_t { kLeft, kRight };
/// Device kinds as signal and device references name them (singular): `arm`, `ft`, `glove`
/// (operator only), `hand` (avatar only). The stations block uses the plural keys.
using devices::DeviceKind;  // the registry's kinds (hil/devices/device_kind.hpp)

[[nodiscard]] const char* toString(Station station) noexcept;
[[nodiscard]] const char* toString(Side side) noexcept;
[[nodiscard]] const char* toString(DeviceKind kind) noexcept;

inline constexpr std::array<Side, 2> kSides{Side::kLeft, Side::kRight};
inline constexpr std::array<Station, 2> kStations{Station::kOperator, Station::kAvatar};

/// One device of one side: simulated, a real device named by URI, or not present at all.
struct DeviceBinding {
  enum class Kind : std::uint8_t { kSim, kReal, kNone };
  Kind kind{Kind::kSim};
  std::string uri;       ///< the real device's URI (kReal only), e.g. "fci://172.16.0.2"
  SourceLocation where;  ///< where the file binds it (none for a default)

  [[nodiscard]] bool present() const noexcept { return kind != Kind::kNone; }
  [[nodiscard]] bool simulated() const noexcept { return kind == Kind::kSim; }
  /// The URI's scheme ("fci", "svh", "smp+can", ...); empty unless kReal.
  [[nodiscard]] std::string scheme() const;
};

/// Per-side bindings of one device kind. Index with `static_cast<size_t>(Side)`.
using SideBindings = std::array<DeviceBinding, 2>;

/// A side's F/T calibration (`calibration: {<station>: {<side>: FILE}}`, a file `hil
/// calibrate-ft` writes; read by the parser): the sensor's bias and the load mounted beyond it,
/// in the sensor frame S. Model and units: controllers/ft_calibration.hpp.
struct FtCalibrationFile {
  std::filesystem::path file;  ///< resolved to an existing, well-formed file
  Vec3 force_bias{};           ///< [N]
  Vec3 torque_bias{};          ///< [Nm]
  double mass{0.0};            ///< beyond the sensor [kg]
  Vec3 com{};                  ///< centre of that mass in S [m]
  bool simulated{false};       ///< `measured_on: simulation`: not for a real sensor
  SourceLocation where;        ///< of the file name in the scenario
};

struct StationDevices {
  SideBindings arms;
  SideBindings ft;
  SideBindings gloves;  ///< operator only; always kNone on the avatar
  SideBindings hands;   ///< avatar only; always kNone on the operator
  /// Per side (index with `static_cast<size_t>(Side)`); unset: the engine compensates a
  /// simulated sensor with its URDF's load and zero bias (a real one must have a file).
  std::array<std::optional<FtCalibrationFile>, 2> ft_calibration;
};

/// Default: every device simulated (the operator has no hands, the avatar no gloves).
struct Stations {
  Stations() {
    operator_station.hands.fill(DeviceBinding{DeviceBinding::Kind::kNone, {}, {}});
    avatar.gloves.fill(DeviceBinding{DeviceBinding::Kind::kNone, {}, {}});
  }
  StationDevices operator_station;
  StationDevices avatar;

  [[nodiscard]] const StationDevices& of(Station station) const noexcept {
    return station == Station::kOperator ? operator_station : avatar;
  }
  [[nodiscard]] const DeviceBinding& binding(Station station, Side side,
                                             DeviceKind kind) const noexcept;
};

/// One direction of the operator <-> avatar link.
struct LinkParams {
  double latency{0.0};  ///< [s] constant one-way delay
  double jitter{0.0};   ///< [s] standard deviation of the delay added on top (delay never < 0)
  double loss{0.0};     ///< probability that a message is dropped
  double reorder{0.0};  ///< probability that a message is held back behind its successor
};

/// How the stations are joined: in one process, in lockstep (the default), or as two processes
/// in real time over authenticated UDP on loopback (`hil run` starts the avatar station as a
/// child, `hil station avatar`).
enum class LinkTransport : std::uint8_t { kInProcess, kUdp };

struct Link {
  LinkParams up;    ///< operator -> avatar (hand pose, hand command)
  LinkParams down;  ///< avatar -> operator (wrench, q, hand feedback, arm status)
  LinkTransport transport{LinkTransport::kInProcess};
  SourceLocation transport_where;  ///< of `transport:` (none when left out)
};

/// Controller options a scenario may override; unset = the controller's own default.
struct OperatorControllerOptions {
  std::optional<bool> predictive_model;  ///< tau_la (the predictive avatar model) on or off
  std::optional<bool> limit_avoidance;   ///< the operator's joint-limit avoidance on or off
  /// Scale of tau_lo (its gains beta_p, beta_v and saturation; 1 = the controller's); 0: none,
  /// while alpha still scales tau_cmd near a limit.
  std::optional<double> limit_avoidance_gain;
  std::optional<double> force_gain;     ///< scale of tau_cmd (1 = the paper's J^T F)
  std::optional<double> feedback_gain;  ///< scale of the rendered avatar wrench tau_h
  std::optional<bool> hand_feedback;    ///< the glove brakes from the avatar's finger currents
};

struct AvatarControllerOptions {
  std::optional<Vec6> stiffness;          ///< [N/m x3, Nm/rad x3] hand-frame spring
  std::optional<Vec6> damping;            ///< [N s/m x3, Nm s/rad x3]
  std::optional<double> init_duration;    ///< [s] fade from the held pose to the command
  std::optional<double> stale_timeout;    ///< [s] no new command arrived for this long: stale
  std::optional<double> max_command_age;  ///< [s] a command sent longer ago than this: stale
  std::optional<double> recovery_delay;   ///< [s] from the reflex to the recovery request
  std::optional<double> recovery_retry;   ///< [s] ask again if still stopped after this
};

/// How the simulated devices are modelled, where a scenario may choose.
struct SimulationOptions {
  /// The Panda's joint friction (Gaz et al. 2019, sim::SimArmConfig::link_friction) in every
  /// simulated arm; unset: the bench's default (kLinkFrictionDefault).
  std::optional<bool> link_friction;
};
inline constexpr bool kLinkFrictionDefault = false;

struct ControllerOptions {
  OperatorControllerOptions operator_arm;
  AvatarControllerOptions avatar_arm;
};

// ---------------------------------------------------------------------------------------------
// The modelled human

/// A palm-centre target of the modelled hand, in the operator station frame.
struct HandKeyframe {
  enum class Kind : std::uint8_t {
    kStart,     ///< `pose: start`: where the operator palm is at t = 0
    kAbsolute,  ///< `xyz` + `rpy`
    kOffset,    ///< `offset` relative to the start pose, station frame; orientation kept
  };
  double t{0.0};  ///< [s]
  Kind kind{Kind::kStart};
  Vec3 xyz{};  ///< [m] kAbsolute: position; kOffset: the offset
  Vec3 rpy{};  ///< [rad] kAbsolute only: roll, pitch, yaw about fixed x, y, z
  SourceLocation where;
};

struct FingerKeyframe {
  double t{0.0};   ///< [s]
  Vec5 flexion{};  ///< 0 open .. 1 closed, thumb, index, middle, ring, pinky
  SourceLocation where;
};

/// The user study's three control modes (paper, "User Study"), per side.
enum class OperatorInput : std::uint8_t {
  kHaptics,       ///< 1: the operator station with force and haptic feedback (the default)
  kNoHaptics,     ///< 2: the station without feedback: no tau_h, no glove brakes
  kVrController,  ///< 3: a handheld VR controller (clutch trigger, hand-pose button) instead
                  ///<    of the operator arm and glove; the modelled hand carries it
};

struct OperatorSide {
  bool scripted{false};  ///< false: the side was not given; the hand holds its start pose
  OperatorInput input{OperatorInput::kHaptics};
  /// kVrController: the intervals [press, release] [s] the trigger is held (increasing, not
  /// overlapping; a release past the run's end holds it to the end).
  std::vector<std::array<double, 2>> trigger;
  /// kVrController: when the hand-pose button is pressed [s] (increasing); each press toggles.
  std::vector<double> button;
  /// kVrController: the defined closed hand pose, as a flexion per finger (thumb .. pinky).
  Vec5 closed{0.0, 1.0, 1.0, 1.0, 1.0};
  /// A recorded trajectory (t, xyz, quaternion, 5 flexions), resolved to an existing file;
  /// empty when keyframes are used. The two are exclusive.
  std::filesystem::path motion;
  std::vector<HandKeyframe> hand;       ///< increasing t; empty: hold the start pose
  std::vector<FingerKeyframe> fingers;  ///< increasing t; empty: fingers open
  double stiffness{400.0};              ///< [N/m] hand spring toward the target
  double damping{40.0};                 ///< [N s/m]
  double rotational_stiffness{10.0};    ///< [Nm/rad]
  double rotational_damping{1.0};       ///< [Nm s/rad]
};

struct OperatorScript {
  std::array<OperatorSide, 2> sides;  ///< by Side
};

// ---------------------------------------------------------------------------------------------
// Events

/// `<station>/<side>/<device>`: the target of device faults, sensor faults, loop stalls.
struct DeviceRef {
  Station station{Station::kAvatar};
  Side side{Side::kRight};
  DeviceKind kind{DeviceKind::kArm};
};

/// `<station>/<side>` (an arm), or `all` where allowed.
struct ArmRef {
  bool all{false};
  Station station{Station::kAvatar};
  Side side{Side::kRight};
};

enum class LinkDirection : std::uint8_t { kUp, kDown, kBoth };

/// A condition trigger: fires on the rising edge of `component(signal) above|below threshold`
/// (the first time it becomes true, including at t = 0 if it holds then), `delay` after it.
struct SignalCondition {
  std::string signal;
  /// Which scalar of the signal: an index, or the vector's norm, max or min element.
  struct Component {
    enum class Kind : std::uint8_t { kIndex, kNorm, kMax, kMin };
    Kind kind{Kind::kIndex};
    std::size_t index{0};
  } component;
  enum class Comparison : std::uint8_t { kAbove, kBelow };
  Comparison comparison{Comparison::kAbove};
  double threshold{0.0};
};

struct PushAction {
  std::string body;      ///< `<station>/<side>/<link>` (e.g. avatar/right/palm) or an object name
  Vec3 force{};          ///< [N] world frame
  Vec3 torque{};         ///< [Nm] world frame
  double duration{0.0};  ///< [s] > 0
};

struct ObjectShape {
  enum class Kind : std::uint8_t { kBox, kCylinder, kSphere };
  Kind kind{Kind::kBox};
  Vec3 size{};                   ///< [m] box: full extents
  std::array<double, 2> hole{};  ///< [m] box: a centred through-hole along its z, x y extents
  double radius{0.0};            ///< [m] cylinder, sphere
  double length{0.0};            ///< [m] cylinder, along its z
};

struct SpawnAction {
  std::string object;             ///< the new object's name
  std::filesystem::path fixture;  ///< resolved object fixture; empty when `shape` is given
  std::optional<ObjectShape> shape;
  double mass{0.0};  ///< [kg] inline shapes; 0 = static
  Vec3 xyz{};        ///< [m] world frame
  Vec3 rpy{};        ///< [rad]
};

struct MoveAction {
  std::string object;
  Vec3 xyz{};               ///< [m] world frame, target
  std::optional<Vec3> rpy;  ///< [rad] target orientation; unset: keep it
  double duration{0.0};     ///< [s] linear in position, slerp in rotation; 0: teleport
};

struct LinkOutageAction {
  LinkDirection direction{LinkDirection::kBoth};
  double duration{0.0};  ///< [s] > 0
};

struct LinkChangeAction {
  LinkDirection direction{LinkDirection::kBoth};
  std::optional<double> latency;  ///< unset: unchanged
  std::optional<double> jitter;
  std::optional<double> loss;
  std::optional<double> reorder;
  std::optional<double> duration;  ///< [s]; unset: from then on
};

struct SensorFaultAction {
  enum class Kind : std::uint8_t { kBias, kNoise, kDropout, kStuck, kNan };
  DeviceRef sensor;  ///< kind kFt (6 values) or kArm (the 7 joint torque sensors)
  Kind kind{Kind::kBias};
  /// bias: added offset; noise: standard deviation of added white noise. One value per
  /// component (6 for ft: N x3, Nm x3; 7 for arm: Nm); a scalar in the file fills them all.
  std::vector<double> value;
  std::optional<double> duration;  ///< [s]; unset: to the end
};

struct DeviceFaultAction {
  enum class Kind : std::uint8_t { kDisconnect, kStall };
  DeviceRef device;
  Kind kind{Kind::kDisconnect};
  std::optional<double> duration;  ///< [s]; unset: to the end
};

struct UserStopAction {
  ArmRef arm;  ///< one arm or all
};

struct UserReleaseAction {
  ArmRef arm;
};

struct CollisionThresholdsAction {
  ArmRef arm;
  std::optional<Vec6> force;           ///< [N x3, Nm x3] Cartesian reflex (upper) thresholds
  std::optional<Vec7> torque;          ///< [Nm] joint reflex (upper) thresholds
  std::optional<Vec6> force_contact;   ///< Cartesian contact (lower) thresholds
  std::optional<Vec7> torque_contact;  ///< joint contact (lower) thresholds
};

struct ControllerStallAction {
  DeviceRef loop;        ///< the loop of that device (e.g. avatar/right/arm: its 1 kHz controller)
  double duration{0.0};  ///< [s] > 0: the loop misses every cycle for that long
};

/// Does nothing: names a moment (a time, or a condition's edge) that criteria refer to with
/// `after` or `during`, e.g. "first contact with the table".
struct MarkAction {
  std::optional<double> duration;  ///< [s] the window `during: <id>` spans; unset: to the end
};

using Action = std::variant<PushAction, SpawnAction, MoveAction, LinkOutageAction, LinkChangeAction,
                            SensorFaultAction, DeviceFaultAction, UserStopAction, UserReleaseAction,
                            CollisionThresholdsAction, ControllerStallAction, MarkAction>;

/// The action's name as written in files (`push`, `link_outage`, ...).
[[nodiscard]] const char* actionName(const Action& action) noexcept;
/// How long the action lasts once fired [s]; unset for instantaneous or open-ended actions.
[[nodiscard]] std::optional<double> actionDuration(const Action& action) noexcept;

struct Event {
  std::string id;
  std::optional<double> at;             ///< [s] time trigger; exclusive with `when`
  std::optional<SignalCondition> when;  ///< condition trigger
  double delay{0.0};                    ///< [s] after the condition's edge (`when` only)
  std::string description;
  Action action;
  SourceLocation where;
};

// ---------------------------------------------------------------------------------------------
// Criteria

/// A time window. `during` absent means the whole run; `during: <event id>` runs from the
/// event's firing to its end (firing + duration, or the end of the run if it has none).
struct Window {
  enum class Kind : std::uint8_t { kWholeRun, kTimes, kEvent };
  Kind kind{Kind::kWholeRun};
  double t0{0.0};  ///< [s] kTimes
  double t1{0.0};  ///< [s] kTimes
  std::string event;
};

struct ReflexCriterion {
  ArmRef arm;
  std::string after;   ///< event id
  double within{0.0};  ///< [s]
};
struct NoReflexCriterion {
  ArmRef arm;  ///< one arm or all
  Window during;
};
struct RecoveredCriterion {
  ArmRef arm;
  std::string after;
  double within{0.0};
};
struct TrackingCriterion {
  ArmRef arm;
  double max_error{0.0};            ///< [m]
  std::optional<double> max_angle;  ///< [rad]
  Window during;
};
struct HoldsPoseCriterion {
  ArmRef arm;
  Window during;
  double max_drift{0.0};  ///< [m]
};
struct FeedbackCriterion {
  Side side{Side::kRight};
  double min_force{0.0};  ///< [N]
  std::string after;
  double within{0.0};
};
struct BrakeCriterion {
  Side side{Side::kRight};
  std::optional<std::size_t> finger;  ///< 0 thumb .. 4 pinky; unset: every finger
  bool engaged{true};
  std::string after;
  double within{0.0};
};
struct WithinLimitsCriterion {
  ArmRef arm;  ///< one arm or all
  Window during;
};
struct GraspCriterion {
  std::string object;
  Side hand{Side::kRight};  ///< the avatar hand
  Window during;
};
struct ObjectPoseCriterion {
  std::string object;
  Vec3 xyz{};             ///< [m] world frame
  double tolerance{0.0};  ///< [m]
  double at{0.0};         ///< [s]
};
struct SignalCriterion {
  std::string signal;
  SignalCondition::Component component;  ///< default index 0 (a scalar signal)
  bool component_given{false};
  std::optional<double> min;
  std::optional<double> max;
  /// The component must get to at least this value at some moment of the window (its peak),
  /// e.g. "without the F/T controller the operator has to push with 15 N or more".
  std::optional<double> reaches;
  Window during;
};

/// `signal` runs ahead of `reference` in time: the shift tau (a whole number of 1 ms cycles in
/// [-search, search]) that minimises the RMS of signal(t) - reference(t + tau) over the window
/// is at least min_lead (and at most max_lead), and that RMS is at most max_error. E.g. the
/// predicted avatar joints against the measured ones received on the operator side (Fig. 6).
struct LeadCriterion {
  std::string signal;                    ///< the one that should lead
  std::string reference;                 ///< the one it should lead
  SignalCondition::Component component;  ///< of both; default index 0 (scalar signals)
  bool component_given{false};
  double min_lead{0.0};            ///< [s]
  std::optional<double> max_lead;  ///< [s]
  double max_error{0.0};           ///< RMS at the best shift, in the signals' unit, > 0
  double search{0.5};              ///< [s] the largest |tau| tried
  Window during;                   ///< kTimes only: [t0, t1], with t0 - search >= 0 and
                                   ///< t1 + search <= duration (the reference is needed there)
};

using CriterionSpec =
    std::variant<ReflexCriterion, NoReflexCriterion, RecoveredCriterion, TrackingCriterion,
                 HoldsPoseCriterion, FeedbackCriterion, BrakeCriterion, WithinLimitsCriterion,
                 GraspCriterion, ObjectPoseCriterion, SignalCriterion, LeadCriterion>;

[[nodiscard]] const char* criterionTypeName(const CriterionSpec& spec) noexcept;

struct Criterion {
  std::string id;  ///< given, or `<type>-<n>` with n its 1-based position in the list
  std::string description;
  CriterionSpec spec;
  SourceLocation where;
};

// ---------------------------------------------------------------------------------------------

struct Scenario {
  std::filesystem::path file;  ///< as given to the parser
  std::string name;            ///< `scenario:`; the JUnit test suite's name
  std::string description;
  double duration{0.0};  ///< [s] > 0
  std::uint64_t seed{0};
  std::filesystem::path world;  ///< resolved to an existing file
  Stations stations;
  Link link;
  ControllerOptions controllers;
  SimulationOptions simulation;
  OperatorScript operator_script;
  std::vector<Event> events;
  std::vector<Criterion> criteria;
  /// `expect: {fail: [...]}`: a negative control. The run passes only when exactly these
  /// criteria fail (and it completes); each still reports its own verdict.
  bool has_expect{false};
  std::vector<std::string> expect_fail;

  [[nodiscard]] const Event* findEvent(std::string_view id) const noexcept;
};

}  // namespace hil::scenario
