#include "hil/engine/engine.hpp"

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <sstream>
#include <variant>
#include <vector>

#include "controllers/pose_math.hpp"
#include "controllers/urdf_to_kdl.hpp"
#include <linux/can.h>
#include <net/if.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "drivers/fci/fci_uri.hpp"
#include "drivers/optional_drivers.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/senseglove/senseglove_uri.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/rdt/rdt_protocol.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "hil/engine/criteria.hpp"
#include "hil/engine/emulation.hpp"
#include "hil/engine/faults.hpp"
#include "hil/engine/human.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/engine/stations.hpp"
#include "hil/link/in_process_link.hpp"
#include "hil/record/recorder.hpp"
#include "hil/runtime/pacer.hpp"
#include "hil/runtime/rng.hpp"
#include "hil/scenario/signals.hpp"

namespace hil::engine {
namespace {

namespace fs = std::filesystem;
using controllers::Isometry3d;
using controllers::Vector3d;
using controllers::Vector6d;
using controllers::Vector7d;
using scenario::DeviceBinding;
using scenario::DeviceKind;
using scenario::Side;
using scenario::Station;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr TimeNs kCycleNs = sim::kStepNs;

std::size_t idx(Side side) { return static_cast<std::size_t>(side); }

TimeNs toNs(double s) { return static_cast<TimeNs>(std::llround(s * 1e9)); }

std::string where(const scenario::Scenario& s, const scenario::SourceLocation& at) {
  std::string w = s.file.string();
  if (at.line > 0) w += ":" + std::to_string(at.line) + ":" + std::to_string(at.column);
  return w + ": ";
}

/// Rng stream ids: one consumer each, so adding one never shifts another's draws.
enum StreamId : std::uint64_t {
  kStreamLinkUp = 10,    // + side
  kStreamLinkDown = 20,  // + side
  kStreamFtSensor = 30,  // + station * 2 + side
  kStreamFaults = 40,    // + device index
  kStreamHand = 60,      // + station * 2 + side
  kStreamGlove = 70,     // + station * 2 + side
};

/// Mass and centre of mass of everything beyond the F/T sensor frame, from the URDF: what a
/// perfect calibration (hil calibrate-ft) of a simulated sensor would find, with zero bias.
controllers::FtCalibration calibrationFromUrdf(const std::string& urdf_path,
                                               const std::string& sensor_link) {
  std::ifstream in(urdf_path);
  std::stringstream text;
  text << in.rdbuf();
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text.str());
  controllers::FtCalibration cal;
  if (!model) return cal;
  const urdf::LinkConstSharedPtr sensor = model->getLink(sensor_link);
  if (!sensor) return cal;
  double mass = 0.0;
  Vector3d moment = Vector3d::Zero();
  struct Item {
    urdf::LinkConstSharedPtr link;
    Isometry3d X_SL;
  };
  std::vector<Item> stack{{sensor, Isometry3d::Identity()}};
  while (!stack.empty()) {
    const Item it = stack.back();
    stack.pop_back();
    if (it.link->inertial) {
      const auto& o = it.link->inertial->origin.position;
      mass += it.link->inertial->mass;
      moment += it.link->inertial->mass * (it.X_SL * Vector3d(o.x, o.y, o.z));
    }
    for (const auto& j : it.link->child_joints) {
      const auto& p = j->parent_to_joint_origin_transform.position;
      const auto& r = j->parent_to_joint_origin_transform.rotation;
      Isometry3d X_PJ = Isometry3d::Identity();
      X_PJ.linear() = Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix();
      X_PJ.translation() = Vector3d(p.x, p.y, p.z);
      stack.push_back({model->getLink(j->child_link_name), it.X_SL * X_PJ});
    }
  }
  cal.mass = mass;
  if (mass > 0.0) cal.com_S = moment / mass;
  return cal;
}

std::array<double, 7> poseVector(const Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return {X.translation().x(), X.translation().y(), X.translation().z(), q.x(), q.y(), q.z(),
          q.w()};
}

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
  std::string prefix;          // "right_"
  std::string scope;           // "avatar/"
  sim::ArmId arm_id;
  sim::BodyId hand_body;       // the palm frame (hand_frame)
  Isometry3d X_WS{Isometry3d::Identity()};  // station frame S in the world
  Isometry3d X_WR{Isometry3d::Identity()};  // the side's reference frame R in the world
  Isometry3d X_WO{Isometry3d::Identity()};  // arm base
  controllers::JointLimits limits;
  controllers::CollisionThresholds thresholds;
  // The arm's model (chain base -> EE), built once: its controllers share it, each with its data.
  std::shared_ptr<const controllers::ArmModel> model;

  std::unique_ptr<sim::SimArm> sim_arm;
  std::unique_ptr<sim::SimFtSensor> sim_ft;
  std::unique_ptr<drivers::Arm> real_arm;
  std::unique_ptr<drivers::FtSensor> real_ft;
  std::unique_ptr<drivers::Hand> real_hand;
  std::unique_ptr<sim::SimHand> sim_hand;
  std::unique_ptr<sim::SimGlove> sim_glove;
  // --emulate: the simulated device behind a real driver's wire, and the emulator (declared
  // after it: destroyed first, since its source reads the simulated device).
  std::unique_ptr<sim::SimFtSensor> emulated_ft_sim;
  std::unique_ptr<drivers::rdt::RdtEmulator> ft_emulator;
  std::unique_ptr<sim::SimHand> emulated_hand_sim;
  std::unique_ptr<drivers::smp::SmpEmulator> hand_emulator;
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
  Bench(const scenario::Scenario& s, std::uint64_t seed, BenchMode mode, bool emulate)
      : sc_(s), seed_(seed), mode_(mode), emulate_(emulate) {
    build();
  }
  ~Bench() override { shutdownDevices(); }

  void run(const RunOptions& options, ScenarioResult& result);
  [[nodiscard]] std::vector<CriterionResult> finish(bool completed);

  // Resolver
  std::size_t object(const std::string& name) override {
    for (std::size_t i = 0; i < object_names_.size(); ++i) {
      if (object_names_[i] == name) return i;
    }
    if (!world_->hasBody(name)) throw std::runtime_error("unknown object '" + name + "'");
    object_names_.push_back(name);
    object_ids_.push_back(world_->body(name));
    obs_.objects_W.push_back(world_->pose(object_ids_.back()));
    return object_names_.size() - 1;
  }
  [[nodiscard]] SignalId signal(const std::string& name) const override { return bus_.find(name); }
  [[nodiscard]] bool armPresent(std::size_t index) const override {
    return slots_[index] != nullptr;
  }

  const LinkSignals& linkSignals(bool up) const { return up ? link_up_sig_ : link_down_sig_; }

 private:
  void build();
  void buildWorld();
  void buildSlot(Station station, Side side);
  void buildStations();
  void buildSignals();
  void buildEvents();
  void buildCriteria();
  void shutdownDevices() noexcept;
  /// Configures and activates a real driver; behind an emulator, while the emulators are pumped.
  void openReal(drivers::Device& device, bool emulated);
  /// smp+can:// without --emulate: SocketCAN must exist here, and the interface.
  void checkSocketCan(const std::string& what, const std::string& uri,
                      const std::string& interface) const;
  void wireFigures(ScenarioResult& result) const;

  void cycle(TimeNs now) noexcept;
  void fire(EventState& e, TimeNs now) noexcept;
  void applyActions(TimeNs now) noexcept;
  void applyHuman(TimeNs now) noexcept;
  void updateSignals(TimeNs now) noexcept;
  void checkConditions(TimeNs now) noexcept;
  void observe(TimeNs now) noexcept;
  void record(std::uint64_t tick, TimeNs now) noexcept;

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

  const scenario::Scenario& sc_;
  std::uint64_t seed_;
  BenchMode mode_;
  bool emulate_;
  EmulatorSet emulators_;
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

  friend ScenarioResult hil::engine::runScenario(const scenario::Scenario&, const RunOptions&);
};

// --- building ----------------------------------------------------------------------------------

void Bench::build() {
  buildWorld();
  for (Station station : scenario::kStations) {
    for (Side side : scenario::kSides) buildSlot(station, side);
  }
  buildStations();
  urdfs_.clear();  // parsed only to build the models
  buildSignals();
  buildEvents();
  buildCriteria();
}

void Bench::buildWorld() {
  try {
    world_desc_ = sim::loadWorldFile(sc_.world.string());
  } catch (const sim::WorldError& e) {
    throw SetupError(e.what());
  }
  // Objects a `spawn` brings in wait parked (no allocation when they appear).
  for (const scenario::Event& e : sc_.events) {
    const auto* spawn = std::get_if<scenario::SpawnAction>(&e.action);
    if (!spawn) continue;
    sim::ObjectDescription o;
    if (!spawn->fixture.empty()) {
      sim::WorldDescription f;
      try {
        f = sim::loadWorldFile(spawn->fixture.string());
      } catch (const sim::WorldError& err) {
        throw SetupError(where(sc_, e.where) + err.what());
      }
      if (f.objects.size() != 1) {
        throw SetupError(where(sc_, e.where) + "the object fixture '" + spawn->fixture.string() +
                         "' must hold exactly one object");
      }
      o = f.objects.front();
    } else if (spawn->shape) {
      const scenario::ObjectShape& sh = *spawn->shape;
      switch (sh.kind) {
        case scenario::ObjectShape::Kind::kBox:
          o.shape = sim::ShapeKind::kBox;
          o.size = Vector3d(sh.size[0], sh.size[1], sh.size[2]);
          o.hole = Eigen::Vector2d(sh.hole[0], sh.hole[1]);
          break;
        case scenario::ObjectShape::Kind::kCylinder:
          o.shape = sim::ShapeKind::kCylinder;
          o.size = Vector3d(sh.radius, sh.length, 0.0);
          break;
        case scenario::ObjectShape::Kind::kSphere:
          o.shape = sim::ShapeKind::kSphere;
          o.size = Vector3d(sh.radius, 0.0, 0.0);
          break;
      }
      o.mass = spawn->mass;
    }
    o.name = spawn->object;
    for (const auto& existing : world_desc_.objects) {
      if (existing.name == o.name) {
        throw SetupError(where(sc_, e.where) + "an object named '" + o.name +
                         "' is already in the world");
      }
    }
    o.parked = true;
    o.kinematic = o.mass <= 0.0;
    world_desc_.objects.push_back(o);
  }
  try {
    world_ = std::make_unique<sim::World>(world_desc_);
  } catch (const sim::WorldError& e) {
    throw SetupError(e.what());
  }
}

void Bench::buildSlot(Station station, Side side) {
  const std::string st = scenario::toString(station);
  const std::string sd = scenario::toString(side);
  const std::string base = st + "/" + sd + "_panda_link0";
  const DeviceBinding& arm_b = sc_.stations.binding(station, side, DeviceKind::kArm);
  if (!arm_b.present()) return;
  if (!world_->hasBody(base)) {
    throw SetupError(sc_.world.string() + ": the world has no " + st + " " + sd + " arm ('" +
                     base + "'), but the scenario's stations use it");
  }
  auto s = std::make_unique<ArmSlot>();
  s->station = station;
  s->side = side;
  s->arm_id = world_->arm(base);
  const sim::ArmInfo& info = world_->armInfo(s->arm_id);
  s->prefix = info.prefix;
  s->scope = info.scope;
  s->hand_body = world_->body(info.scope + info.ee_link);
  s->X_WO = info.X_WO;
  s->limits = {info.q_min, info.q_max, info.dq_max, info.tau_max};
  urdf::ModelInterfaceSharedPtr& arm_urdf = urdfs_[info.urdf_path];
  if (!arm_urdf) arm_urdf = controllers::parseUrdfFile(info.urdf_path);
  s->model = std::make_shared<const controllers::ArmModel>(
      controllers::ArmModel::fromUrdf(*arm_urdf, info.urdf_path, info.base_link, info.ee_link));
  const std::string root = info.scope + "world";
  s->X_WS = world_->hasBody(root) ? world_->pose(world_->body(root)) : Isometry3d::Identity();
  // The side's reference frame R: at the palm's start position, with the station's axes, so
  // that moving the operator's palm by d in its station moves the avatar's by d in its own.
  s->X_WR.linear() = s->X_WS.linear();
  s->X_WR.translation() = world_->pose(s->hand_body).translation();

  const std::string name = st + "/" + sd;
  const std::uint64_t dev = armIndex(station, side);
  s->arm_faults = std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev));
  s->ft_faults = std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 1));
  s->hand_faults = std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 2));
  s->glove_faults = std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 3));

  // Arm.
  drivers::Arm* arm = nullptr;
  if (arm_b.simulated()) {
    sim::SimArmConfig cfg;
    cfg.base_link = base;
    cfg.model = std::make_shared<const controllers::ArmModel>(
        sim::SimArm::deviceModel(*world_, s->arm_id, *arm_urdf));
    if (station == Station::kOperator) {
      // The operator pushes the handle on purpose: the operator arms' reflex thresholds are
      // set high (joint: the torque limits; Cartesian: 100 N, 30 Nm), as the operator station
      // configures the real arms, so only a real collision stops them.
      cfg.thresholds.upper_torque = {87, 87, 87, 87, 12, 12, 12};
      cfg.thresholds.lower_torque = {40, 40, 40, 40, 6, 6, 6};
      cfg.thresholds.upper_force = {100, 100, 100, 30, 30, 30};
      cfg.thresholds.lower_force = {50, 50, 50, 15, 15, 15};
    }
    s->sim_arm = std::make_unique<sim::SimArm>(*world_, name + "/arm", cfg);
    arm = s->sim_arm.get();
    s->thresholds = cfg.thresholds;
  } else if (arm_b.scheme() == "fci") {
    const std::string what = sc_.file.string() + ": " + name + " arm '" + arm_b.uri + "': ";
    const drivers::fci::FciUriParse parsed = drivers::fci::parseFciUri(arm_b.uri);
    if (!parsed.ok) throw SetupError(what + parsed.error);
    if (!drivers::kFciDriverBuilt) throw SetupError(what + drivers::kFciNotBuilt);
    // The FCI arm clocks itself (libfranka's control loop calls the bench), while a scenario
    // runs in lockstep with the simulated world, which no real arm can follow.
    throw SetupError(what + "a real FCI arm cannot run in lockstep with the simulated world; "
                     "bench it with `hil bench " + arm_b.uri + "`");
  } else {
    throw SetupError(sc_.file.string() + ": " + name + " arm '" + arm_b.uri +
                     "': unknown arm URI scheme (expected sim or fci://HOST)");
  }
  s->arm = std::make_unique<FaultyArm>(*arm, *s->arm_faults);

  // Wrist F/T sensor.
  const DeviceBinding& ft_b = sc_.stations.binding(station, side, DeviceKind::kFt);
  drivers::FtSensor* ft = nullptr;
  if (!ft_b.present()) {
    throw SetupError(sc_.file.string() + ": " + name + " has an arm but no F/T sensor; the "
                     "controllers need the wrist sensor");
  }
  // The simulated sensor of this slot, as `sim` has it (an emulator's truth uses the same).
  sim::SimFtSensorConfig sim_ft_cfg;
  sim_ft_cfg.arm_base_link = base;
  sim_ft_cfg.seed =
      runtime::Rng::stream(seed_, kStreamFtSensor + dev).uniform() * 9.007199254740992e15;
  const bool run_mode = mode_ == BenchMode::kRun;
  if (ft_b.simulated()) {
    s->sim_ft = std::make_unique<sim::SimFtSensor>(*world_, name + "/ft", sim_ft_cfg);
    ft = s->sim_ft.get();
  } else if (ft_b.scheme() == "hexe" || ft_b.scheme() == "netft") {
    const drivers::rdt::UriParse parsed = drivers::rdt::parseUri(ft_b.uri);
    if (!parsed.ok) {
      throw SetupError(sc_.file.string() + ": " + name + " ft '" + ft_b.uri + "': " + parsed.error);
    }
    drivers::RdtFtSensorConfig cfg;
    cfg.uri = ft_b.uri;
    if (emulate_ && run_mode) {
      const drivers::rdt::Endpoint& ep = parsed.endpoint;
      // The URI's rate and filter are the sensor's settings: the simulated sensor samples and
      // filters so, and the emulator passes its samples through (one filter, not two).
      if (ep.rate_hz) sim_ft_cfg.period = controllers::kNsPerSecond / *ep.rate_hz;
      if (ep.filter) {
        const double fc = drivers::rdt::cutoffHz(*ep.filter);
        sim_ft_cfg.cutoff_hz = fc > 0.0 ? fc : 1e12;  // "none": no low-pass (alpha = 1 - 1e-10)
      }
      s->emulated_ft_sim =
          std::make_unique<sim::SimFtSensor>(*world_, name + "/ft (emulated)", sim_ft_cfg);
      drivers::rdt::RdtEmulatorConfig ec;
      ec.pumped = true;
      ec.scaling = ep.scaling;
      ec.rate_hz = static_cast<std::uint32_t>(controllers::kNsPerSecond / sim_ft_cfg.period);
      ec.source_filters = true;
      ec.sample_source = SimFtSampleSource(*s->emulated_ft_sim, *world_);
      const bool literal = isLiteralLoopback(ep.host);
      ec.port = literal ? ep.port : 0;
      try {
        s->ft_emulator = std::make_unique<drivers::rdt::RdtEmulator>(std::move(ec));
      } catch (const std::exception& e) {
        throw SetupError(sc_.file.string() + ": " + name + " ft '" + ft_b.uri +
                         "': --emulate: " + e.what());
      }
      if (!literal) cfg.uri = withLoopbackAuthority(ft_b.uri, s->ft_emulator->port());
      emulators_.add(*s->ft_emulator);
    }
    s->real_ft = std::make_unique<drivers::RdtFtSensor>(name + "/ft", cfg);
    ft = s->real_ft.get();
  } else {
    throw SetupError(sc_.file.string() + ": " + name + " ft '" + ft_b.uri +
                     "': unknown F/T URI scheme (expected sim, hexe:// or netft://)");
  }
  s->ft = std::make_unique<FaultyFtSensor>(*ft, *s->ft_faults);

  // Hand (avatar) / glove (operator). The simulated right hand is an SVH, the left an SIH, as
  // on the paper's avatar.
  if (station == Station::kAvatar) {
    const DeviceBinding& hb = sc_.stations.binding(station, side, DeviceKind::kHand);
    drivers::Hand* hand = nullptr;
    sim::SimHandConfig sim_hand_cfg;
    sim_hand_cfg.kind =
        side == Side::kRight ? sim::SimHandConfig::Kind::kSvh : sim::SimHandConfig::Kind::kSih;
    sim_hand_cfg.arm_base_link = base;
    sim_hand_cfg.seed =
        runtime::Rng::stream(seed_, kStreamHand + dev).uniform() * 9.007199254740992e15;
    const std::string what = name + " hand '" + hb.uri + "'";
    if (hb.simulated()) {
      s->sim_hand = std::make_unique<sim::SimHand>(*world_, name + "/hand", sim_hand_cfg);
      hand = s->sim_hand.get();
    } else if (hb.present()) {
      if (hb.scheme() == "svh") {
        if (emulate_) {
          throw SetupError(sc_.file.string() + ": " + what +
                           ": --emulate has no simulation-backed SVH emulator (the SVH driver "
                           "homes every channel against its hard stop at configure, which the "
                           "simulated hand cannot do while the world stands still); use sim for "
                           "this hand");
        }
        drivers::SvhHandConfig cfg;
        cfg.uri = hb.uri;
        s->real_hand = std::make_unique<drivers::SvhHand>(name + "/hand", cfg);
      } else if (hb.scheme() == "smp+can") {
        const drivers::smp::HandUriParse parsed =
            drivers::smp::parseHandUri(hb.uri, drivers::smp::kSihChannels);
        if (!parsed.ok) throw SetupError(sc_.file.string() + ": " + what + ": " + parsed.error);
        drivers::SmpHandConfig cfg;
        cfg.uri = hb.uri;
        if (!emulate_) {
          checkSocketCan(what, hb.uri, parsed.uri.interface);
        } else if (run_mode) {
          // An SMP hand is an SIH (5 modules) whichever side it is on.
          sim_hand_cfg.kind = sim::SimHandConfig::Kind::kSih;
          s->emulated_hand_sim =
              std::make_unique<sim::SimHand>(*world_, name + "/hand (emulated)", sim_hand_cfg);
          drivers::smp::SmpEmulatorConfig ec;
          ec.pumped = true;
          ec.first_module = parsed.uri.first_module;
          ec.modules = drivers::smp::kSihChannels;
          ec.referenced_at_start = true;  // the simulated hand homes at configure
          ec.current_limit_A = drivers::smp::kSihChannelSpecs[0].current_limit_A;
          ec.physics = std::make_unique<SimHandModulePhysics>(*s->emulated_hand_sim, *world_);
          s->hand_emulator = std::make_unique<drivers::smp::SmpEmulator>(std::move(ec));
          cfg.transport_fd = s->hand_emulator->takeHostFd();
          // The driver's rate limit runs on the wall clock (emulation.hpp): the station's 100 Hz
          // hand period keeps the bus budget in simulated time.
          cfg.min_command_interval = 0;
          emulators_.add(*s->hand_emulator);
        }
        s->real_hand = std::make_unique<drivers::SmpHand>(name + "/hand", cfg);
      } else {
        throw SetupError(sc_.file.string() + ": " + name + " hand '" + hb.uri +
                         "': no driver for this URI scheme in this build");
      }
      hand = s->real_hand.get();
    }
    if (hand) s->hand = std::make_unique<FaultyHand>(*hand, *s->hand_faults);
  } else {
    const DeviceBinding& gb = sc_.stations.binding(station, side, DeviceKind::kGlove);
    if (gb.simulated()) {
      sim::SimGloveConfig cfg;
      cfg.seed = runtime::Rng::stream(seed_, kStreamGlove + dev).uniform() * 9.007199254740992e15;
      s->sim_glove = std::make_unique<sim::SimGlove>(*world_, name + "/glove", cfg);
      s->glove = std::make_unique<FaultyGlove>(*s->sim_glove, *s->glove_faults);
    } else if (gb.present()) {
      const std::string what = sc_.file.string() + ": " + name + " glove '" + gb.uri + "': ";
      const drivers::senseglove::GloveUriParse parsed = drivers::senseglove::parseGloveUri(gb.uri);
      if (!parsed.ok) throw SetupError(what + parsed.error);
      if (!drivers::kSenseGloveDriverBuilt) throw SetupError(what + drivers::kSenseGloveNotBuilt);
      throw SetupError(what + "the SenseGlove driver is not wired into hil run yet (its samples "
                       "run on the wall clock); use sim for this glove");
    }
  }

  // Simulated devices (and the simulated devices behind emulators) first, in the order the
  // world's step hooks are to run; then the real drivers, only to run (checkRunnable never
  // opens one).
  s->arm->configure();
  if (s->sim_ft) s->ft->configure();
  if (s->emulated_ft_sim) s->emulated_ft_sim->configure();
  if (s->sim_hand) s->hand->configure();
  if (s->emulated_hand_sim) s->emulated_hand_sim->configure();
  if (s->glove) s->glove->configure();
  s->arm->activate();
  if (s->sim_ft) s->ft->activate();
  if (s->emulated_ft_sim) s->emulated_ft_sim->activate();
  if (s->sim_hand) s->hand->activate();
  if (s->emulated_hand_sim) s->emulated_hand_sim->activate();
  if (s->glove) s->glove->activate();
  if (run_mode && s->real_ft) openReal(*s->ft, s->ft_emulator != nullptr);
  if (run_mode && s->real_hand) openReal(*s->hand, s->hand_emulator != nullptr);
  slots_[armIndex(station, side)] = std::move(s);
}

void Bench::openReal(drivers::Device& device, bool emulated) {
  const auto open = [&device] {
    device.configure();
    device.activate();
  };
  try {
    if (emulated) {
      emulators_.runWhilePumping(open);
    } else {
      open();
    }
  } catch (const std::exception& e) {
    // The driver's message names the device and quotes its URI.
    throw SetupError(sc_.file.string() + ": " + e.what() +
                     (emulated ? " (against its --emulate emulator)" : ""));
  }
}

void Bench::checkSocketCan(const std::string& what, const std::string& uri,
                           const std::string& interface) const {
  // A probe, not the device: an unbound CAN_RAW socket, closed at once.
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int err = errno;
    throw SetupError(sc_.file.string() + ": " + what + ": this kernel has no CAN sockets "
                     "(socket(PF_CAN, SOCK_RAW, CAN_RAW): " + std::strerror(err) +
                     "), so '" + uri + "' cannot reach a bus here; run with `hil run --emulate` "
                     "to put the SMP emulator, backed by the simulated hand, behind the driver "
                     "on a socket pair, or use sim for this hand");
  }
  ::close(fd);
  if (::if_nametoindex(interface.c_str()) == 0) {
    throw SetupError(sc_.file.string() + ": " + what + ": no CAN interface '" + interface +
                     "' on this machine (bring it up, or run with `hil run --emulate`)");
  }
}

/// The arm's joint positions as the world starts them [rad].
Vector7d startPosture(const ArmSlot& s) {
  controllers::ArmState state;
  if (!s.arm->read(0, state).ok()) return sim::pandaReadyPose();
  return controllers::toVector(state.q);
}

void Bench::buildStations() {
  for (Side side : scenario::kSides) {
    ArmSlot* op = slot(Station::kOperator, side);
    ArmSlot* av = slot(Station::kAvatar, side);
    const auto& op_opts = sc_.controllers.operator_arm;
    const auto& av_opts = sc_.controllers.avatar_arm;
    const controllers::HandMappingConfig mapping =
        side == Side::kRight ? controllers::svhHandMapping() : controllers::sihHandMapping();
    if (av) {
      const sim::ArmInfo& info = world_->armInfo(av->arm_id);
      AvatarSideConfig cfg;
      if (av_opts.stiffness) cfg.arm.stiffness = Eigen::Map<const Vector6d>(av_opts.stiffness->data());
      if (av_opts.damping) cfg.arm.damping = Eigen::Map<const Vector6d>(av_opts.damping->data());
      if (av_opts.init_duration) cfg.arm.init_duration = *av_opts.init_duration;
      if (av_opts.stale_timeout) cfg.arm.stale_timeout = *av_opts.stale_timeout;
      if (av_opts.recovery_delay) cfg.arm.recovery_delay = *av_opts.recovery_delay;
      if (av_opts.recovery_retry) cfg.arm.recovery_retry = *av_opts.recovery_retry;
      cfg.sensor_link = info.ft_sensor_frame;
      cfg.hand_link = info.ee_link;
      // The elbow's null-space pull goes to the start posture: the pose the world file chose
      // as convenient for this mounting (the paper's q_n), not the floor-mounted Panda's.
      cfg.arm.q_nullspace = startPosture(*av);
      cfg.X_RA = av->X_WR.inverse() * av->X_WO;
      cfg.ft_calibration = calibrationFromUrdf(info.urdf_path, info.ft_sensor_frame);
      cfg.hand_mapping = mapping;
      avatar_[idx(side)] =
          std::make_unique<AvatarSideStation>(*av->arm, *av->ft, av->hand.get(), av->model, cfg);
    }
    if (op) {
      const sim::ArmInfo& info = world_->armInfo(op->arm_id);
      OperatorSideConfig cfg;
      cfg.sensor_link = info.ft_sensor_frame;
      cfg.hand_link = info.ee_link;
      cfg.arm.q_nullspace = startPosture(*op);
      cfg.arm.ft_calibration = calibrationFromUrdf(info.urdf_path, info.ft_sensor_frame);
      if (op_opts.predictive_model) cfg.arm.predictive_model = *op_opts.predictive_model;
      if (op_opts.force_gain) cfg.arm.force_gain = *op_opts.force_gain;
      if (op_opts.feedback_gain) cfg.arm.feedback_gain = *op_opts.feedback_gain;
      if (op_opts.hand_feedback) cfg.hand_feedback = *op_opts.hand_feedback;
      if (op_opts.limit_avoidance && !*op_opts.limit_avoidance) {
        // Off: no avoidance torque and no scaling of tau_cmd (zero-width activation bands).
        cfg.arm.operator_limits.beta_p = cfg.arm.operator_limits.beta_v = 0.0;
        cfg.arm.operator_limits.t_p = cfg.arm.operator_limits.t_v = 1e-12;
      }
      cfg.arm.X_RO = op->X_WR.inverse() * op->X_WO;
      cfg.hand_mapping = mapping;
      std::string av_hand = info.ee_link;
      if (av) {
        av_hand = world_->armInfo(av->arm_id).ee_link;
        cfg.arm.X_RA = av->X_WR.inverse() * av->X_WO;
        cfg.stale_timeout = avatar_[idx(side)]->config().arm.stale_timeout;
      }
      cfg.avatar_hand_link = av_hand;
      operator_[idx(side)] = std::make_unique<OperatorSideStation>(
          *op->arm, *op->ft, op->glove.get(), op->model, av ? av->model : op->model, cfg);
      if (op->sim_arm) {
        const scenario::OperatorSide& script = sc_.operator_script.sides[idx(side)];
        const Isometry3d X_SH0 = op->X_WS.inverse() * world_->pose(op->hand_body);
        try {
          human_[idx(side)] = std::make_unique<ModelledHuman>(script, X_SH0);
        } catch (const MotionFileError& e) {
          throw SetupError(e.what());
        }
        human_last_X_WH_[idx(side)] = world_->pose(op->hand_body);
      }
    }
    const auto toLink = [](const scenario::LinkParams& p) {
      return link::LinkParams{p.latency, p.jitter, p.loss, p.reorder};
    };
    up_params_[idx(side)] = toLink(sc_.link.up);
    down_params_[idx(side)] = toLink(sc_.link.down);
    up_[idx(side)] = std::make_unique<link::InProcessLink<link::UpMessage>>(
        up_params_[idx(side)], runtime::Rng::stream(seed_, kStreamLinkUp + idx(side)));
    down_[idx(side)] = std::make_unique<link::InProcessLink<link::DownMessage>>(
        down_params_[idx(side)], runtime::Rng::stream(seed_, kStreamLinkDown + idx(side)));
  }
}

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
  }
  for (int up = 0; up < 2; ++up) {
    LinkSignals& l = up ? link_up_sig_ : link_down_sig_;
    const std::string p = up ? "link/up/" : "link/down/";
    l.delay = bus_.find(p + "delay");
    l.outage = bus_.find(p + "outage");
    l.sent = bus_.find(p + "sent");
    l.delivered = bus_.find(p + "delivered");
    l.lost = bus_.find(p + "lost");
  }
}

sim::BodyId resolveBody(const sim::World& world, const scenario::Scenario& sc,
                        const scenario::Event& e, const std::string& name) {
  // `<station>/<side>/<link>`: the link `<side>_<link>` of that station's assembly; `palm` is
  // the palm centre frame (hand_frame). Anything else is an object of the world.
  const auto first = name.find('/');
  const auto second = first == std::string::npos ? first : name.find('/', first + 1);
  if (second != std::string::npos) {
    std::string link = name.substr(second + 1);
    if (link == "palm") link = "hand_frame";
    const std::string full = name.substr(0, first) + "/" + name.substr(first + 1, second - first - 1) +
                             "_" + link;
    if (world.hasBody(full)) return world.body(full);
    throw SetupError(where(sc, e.where) + "no body '" + name + "' (looked for the link '" +
                     full + "' in the world)");
  }
  if (world.hasBody(name)) return world.body(name);
  throw SetupError(where(sc, e.where) + "no body or object '" + name + "' in the world");
}

void Bench::buildEvents() {
  for (const scenario::Event& e : sc_.events) {
    EventState st;
    st.event = &e;
    if (e.when) {
      st.signal = bus_.find(e.when->signal);
      if (!st.signal.valid()) {
        throw SetupError(where(sc_, e.where) + "this run does not record '" + e.when->signal +
                         "' (see hil signals)");
      }
    }
    std::visit(
        [&](const auto& a) {
          using T = std::decay_t<decltype(a)>;
          if constexpr (std::is_same_v<T, scenario::PushAction>) {
            st.body = resolveBody(*world_, sc_, e, a.body);
          } else if constexpr (std::is_same_v<T, scenario::SpawnAction>) {
            st.body = world_->body(a.object);
          } else if constexpr (std::is_same_v<T, scenario::MoveAction>) {
            if (!world_->hasBody(a.object)) {
              throw SetupError(where(sc_, e.where) + "no object '" + a.object + "' to move");
            }
            st.body = world_->body(a.object);
            bool movable = false;
            for (const auto& o : world_desc_.objects) {
              if (o.name == a.object) movable = o.mass > 0.0 || o.kinematic || o.parked;
            }
            if (!movable) {
              throw SetupError(where(sc_, e.where) + "'" + a.object +
                               "' is static in the world file; only objects with mass or "
                               "spawned ones can be moved");
            }
          } else if constexpr (std::is_same_v<T, scenario::UserStopAction> ||
                               std::is_same_v<T, scenario::UserReleaseAction>) {
            forArms(a.arm, [&](ArmSlot& s) {
              if (!s.sim_arm) {
                throw SetupError(where(sc_, e.where) +
                                 "a user stop can only be scripted on a simulated arm (press "
                                 "the real one's button)");
              }
            });
          } else if constexpr (std::is_same_v<T, scenario::SensorFaultAction> ||
                               std::is_same_v<T, scenario::DeviceFaultAction> ||
                               std::is_same_v<T, scenario::ControllerStallAction>) {
            const scenario::DeviceRef ref = [&] {
              if constexpr (std::is_same_v<T, scenario::SensorFaultAction>) return a.sensor;
              else if constexpr (std::is_same_v<T, scenario::DeviceFaultAction>) return a.device;
              else return a.loop;
            }();
            if (!slot(ref.station, ref.side)) {
              throw SetupError(where(sc_, e.where) + "the " + scenario::toString(ref.station) +
                               " " + scenario::toString(ref.side) + " side has no arm in this run");
            }
          }
        },
        e.action);
    events_.push_back(st);
    event_times_.ids.push_back(e.id);
    event_times_.fired.push_back(kNaN);
    event_times_.ends.push_back(kNaN);
  }
}

void Bench::buildCriteria() {
  obs_.bus = &bus_;
  obs_.events = &event_times_;
  for (const scenario::Criterion& c : sc_.criteria) {
    try {
      criteria_.push_back(makeEvaluator(c, sc_, event_times_, *this));
    } catch (const std::runtime_error& e) {
      throw SetupError(where(sc_, c.where) + e.what());
    }
  }
}

void Bench::shutdownDevices() noexcept {
  for (auto& s : slots_) {
    if (!s) continue;
    if (s->glove) s->glove->shutdown();
    if (s->hand) s->hand->shutdown();
    if (s->ft) s->ft->shutdown();
    if (s->arm) s->arm->shutdown();
  }
}

// --- the cycle ---------------------------------------------------------------------------------

void Bench::fire(EventState& e, TimeNs now) noexcept {
  e.fired = true;
  const std::size_t i = static_cast<std::size_t>(&e - events_.data());
  event_times_.fired[i] = static_cast<double>(now) * 1e-9;
  if (observer_) {
    try {
      observer_->onEvent(e.event->id, event_times_.fired[i]);
    } catch (...) {
      // An observer's failure (a frame that could not be rendered) never stops the run.
    }
  }
  const std::optional<double> d = scenario::actionDuration(e.event->action);
  e.end_at = d ? now + toNs(*d) : kForever;
  if (d) event_times_.ends[i] = static_cast<double>(e.end_at) * 1e-9;
  std::visit(
      [&](const auto& a) {
        using T = std::decay_t<decltype(a)>;
        if constexpr (std::is_same_v<T, scenario::SpawnAction>) {
          Isometry3d X = Isometry3d::Identity();
          X.linear() = (Eigen::AngleAxisd(a.rpy[2], Vector3d::UnitZ()) *
                        Eigen::AngleAxisd(a.rpy[1], Vector3d::UnitY()) *
                        Eigen::AngleAxisd(a.rpy[0], Vector3d::UnitX()))
                           .toRotationMatrix();
          X.translation() = Vector3d(a.xyz[0], a.xyz[1], a.xyz[2]);
          world_->spawnObject(e.body, X);
        } else if constexpr (std::is_same_v<T, scenario::MoveAction>) {
          e.X_start = world_->pose(e.body);
        } else if constexpr (std::is_same_v<T, scenario::LinkOutageAction>) {
          for (int up = 0; up < 2; ++up) {
            const bool applies = a.direction == scenario::LinkDirection::kBoth ||
                                 (a.direction == scenario::LinkDirection::kUp) == (up == 1);
            if (!applies) continue;
            outage_from_[static_cast<std::size_t>(up)] = now;
            outage_until_[static_cast<std::size_t>(up)] = e.end_at;
            for (Side side : scenario::kSides) {
              if (up) up_[idx(side)]->setOutage(now, e.end_at);
              else down_[idx(side)]->setOutage(now, e.end_at);
            }
          }
        } else if constexpr (std::is_same_v<T, scenario::LinkChangeAction>) {
          for (int up = 0; up < 2; ++up) {
            const bool applies = a.direction == scenario::LinkDirection::kBoth ||
                                 (a.direction == scenario::LinkDirection::kUp) == (up == 1);
            if (!applies) continue;
            for (Side side : scenario::kSides) {
              link::LinkParams p = up ? up_[idx(side)]->params() : down_[idx(side)]->params();
              if (a.latency) p.latency = *a.latency;
              if (a.jitter) p.jitter = *a.jitter;
              if (a.loss) p.loss = *a.loss;
              if (a.reorder) p.reorder = *a.reorder;
              if (up) up_[idx(side)]->setParams(p);
              else down_[idx(side)]->setParams(p);
            }
          }
          e.restore_pending = a.duration.has_value();
        } else if constexpr (std::is_same_v<T, scenario::SensorFaultAction>) {
          ArmSlot* s = slot(a.sensor.station, a.sensor.side);
          FaultState* f = a.sensor.kind == DeviceKind::kFt ? s->ft_faults.get()
                          : a.sensor.kind == DeviceKind::kHand ? s->hand_faults.get()
                          : a.sensor.kind == DeviceKind::kGlove ? s->glove_faults.get()
                                                                : s->arm_faults.get();
          f->setSensorFault(a.kind, a.value, now, e.end_at);
        } else if constexpr (std::is_same_v<T, scenario::DeviceFaultAction>) {
          ArmSlot* s = slot(a.device.station, a.device.side);
          FaultState* f = a.device.kind == DeviceKind::kFt ? s->ft_faults.get()
                          : a.device.kind == DeviceKind::kHand ? s->hand_faults.get()
                          : a.device.kind == DeviceKind::kGlove ? s->glove_faults.get()
                                                                : s->arm_faults.get();
          f->setDeviceFault(a.kind, now, e.end_at);
        } else if constexpr (std::is_same_v<T, scenario::UserStopAction>) {
          forArms(a.arm, [](ArmSlot& s) { s.sim_arm->setUserStop(true); });
        } else if constexpr (std::is_same_v<T, scenario::UserReleaseAction>) {
          forArms(a.arm, [](ArmSlot& s) { s.sim_arm->setUserStop(false); });
        } else if constexpr (std::is_same_v<T, scenario::CollisionThresholdsAction>) {
          forArms(a.arm, [&](ArmSlot& s) {
            if (a.force) std::copy(a.force->begin(), a.force->end(), s.thresholds.upper_force.begin());
            if (a.torque) std::copy(a.torque->begin(), a.torque->end(), s.thresholds.upper_torque.begin());
            if (a.force_contact) {
              std::copy(a.force_contact->begin(), a.force_contact->end(), s.thresholds.lower_force.begin());
            }
            if (a.torque_contact) {
              std::copy(a.torque_contact->begin(), a.torque_contact->end(), s.thresholds.lower_torque.begin());
            }
            for (std::size_t j = 0; j < 6; ++j) {
              s.thresholds.lower_force[j] = std::min(s.thresholds.lower_force[j], s.thresholds.upper_force[j]);
            }
            for (std::size_t j = 0; j < 7; ++j) {
              s.thresholds.lower_torque[j] = std::min(s.thresholds.lower_torque[j], s.thresholds.upper_torque[j]);
            }
            try {
              s.arm->setCollisionBehavior(s.thresholds);
            } catch (...) {
              // A driver that refuses keeps its thresholds; the criteria will show it.
            }
          });
        } else if constexpr (std::is_same_v<T, scenario::ControllerStallAction>) {
          slot(a.loop.station, a.loop.side)->stalled_until = e.end_at;
        }
      },
      e.event->action);
}

void Bench::applyActions(TimeNs now) noexcept {
  for (EventState& e : events_) {
    if (!e.fired || now >= e.end_at) {
      if (e.fired && e.restore_pending && now >= e.end_at) {  // a timed link change ends
        e.restore_pending = false;
        const auto& a = std::get<scenario::LinkChangeAction>(e.event->action);
        for (Side side : scenario::kSides) {
          if (a.direction != scenario::LinkDirection::kDown) up_[idx(side)]->setParams(up_params_[idx(side)]);
          if (a.direction != scenario::LinkDirection::kUp) down_[idx(side)]->setParams(down_params_[idx(side)]);
        }
      }
      if (!(e.fired && now >= e.end_at && std::holds_alternative<scenario::MoveAction>(e.event->action))) {
        continue;
      }
    }
    if (const auto* push = std::get_if<scenario::PushAction>(&e.event->action)) {
      const Isometry3d X = world_->pose(e.body);
      world_->applyExternalForce(e.body, Vector3d(push->force[0], push->force[1], push->force[2]),
                                 X.translation());
      world_->applyExternalTorque(e.body,
                                  Vector3d(push->torque[0], push->torque[1], push->torque[2]));
    } else if (const auto* move = std::get_if<scenario::MoveAction>(&e.event->action)) {
      Isometry3d X_goal = e.X_start;
      X_goal.translation() = Vector3d(move->xyz[0], move->xyz[1], move->xyz[2]);
      if (move->rpy) {
        const auto& r = *move->rpy;
        X_goal.linear() = (Eigen::AngleAxisd(r[2], Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(r[1], Vector3d::UnitY()) *
                           Eigen::AngleAxisd(r[0], Vector3d::UnitX()))
                              .toRotationMatrix();
      }
      const double total = static_cast<double>(e.end_at - toNs(event_times_.fired[static_cast<std::size_t>(&e - events_.data())]));
      const double done = static_cast<double>(now + kCycleNs) -
                          event_times_.fired[static_cast<std::size_t>(&e - events_.data())] * 1e9;
      const double s = total > 0.0 ? std::clamp(done / total, 0.0, 1.0) : 1.0;
      if (now >= e.end_at + kCycleNs) continue;  // arrived: leave it there
      try {
        world_->setObjectPose(e.body, controllers::interpolate(e.X_start, X_goal, s));
      } catch (...) {
      }
    }
  }
}

void Bench::applyHuman(TimeNs now) noexcept {
  const double t = static_cast<double>(now) * 1e-9;
  for (Side side : scenario::kSides) {
    ModelledHuman* h = human_[idx(side)].get();
    ArmSlot* op = slot(Station::kOperator, side);
    if (!h || !op) continue;
    const Isometry3d X_WH = world_->pose(op->hand_body);
    const Isometry3d X_SH = op->X_WS.inverse() * X_WH;
    const Eigen::Matrix3d R_SW = op->X_WS.linear().transpose();
    const Vector3d S_v = R_SW * world_->velocity(op->hand_body);
    // Angular velocity from the last two poses: the world reports linear velocity only.
    const Vector3d W_omega = controllers::rotationVector(
                                 X_WH.linear() * human_last_X_WH_[idx(side)].linear().transpose()) /
                             sim::kStepS;
    human_last_X_WH_[idx(side)] = X_WH;
    const HumanTarget target = h->sample(t);
    const HumanWrench w = h->wrench(target, X_SH, S_v, R_SW * W_omega);
    human_target_[idx(side)] = target;
    if (op->sim_glove) op->sim_glove->setHumanFlexion(target.flexion);
    human_wrench_[idx(side)] = w;
    world_->applyExternalForce(op->hand_body, op->X_WS.linear() * w.S_f, X_WH.translation());
    world_->applyExternalTorque(op->hand_body, op->X_WS.linear() * w.S_m);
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
    if (!op || now < s->stalled_until) continue;
    const std::optional<link::DownMessage> down = down_[idx(side)]->receive(now);
    if (op->step(now, down, up_msg_[idx(side)])) up_[idx(side)]->send(now, up_msg_[idx(side)]);
  }
  for (Side side : scenario::kSides) {
    AvatarSideStation* av = avatar_[idx(side)].get();
    ArmSlot* s = slot(Station::kAvatar, side);
    if (!av || now < s->stalled_until) continue;
    const std::optional<link::UpMessage> up = up_[idx(side)]->receive(now);
    if (av->step(now, up, down_msg_[idx(side)])) down_[idx(side)]->send(now, down_msg_[idx(side)]);
  }
  updateSignals(now);
  checkConditions(now);
  observe(now);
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
      const OperatorCycle& c = operator_[idx(s.side)]->cycle();
      arm = &c.arm, arm_ok = c.arm_ok;
      bus_.set(g.tau_c, c.command.tau_J);
      bus_.set(g.wrench_raw, c.ft.S_F);
      bus_.set(g.wrench, operator_[idx(s.side)]->output().H_F_human);
      if (c.glove_ok) {
        bus_.set(g.glove_angle, c.glove.angle);
        std::array<double, 5> engaged{};
        for (std::size_t f = 0; f < 5; ++f) engaged[f] = c.glove.brake_engaged[f] ? 1.0 : 0.0;
        bus_.set(g.glove_brake_engaged, engaged);
      }
      if (s.sim_glove) bus_.set(g.glove_flexion, s.sim_glove->flexion());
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
      const AvatarSideStation& st = *avatar_[idx(s.side)];
      const AvatarCycle& c = st.cycle();
      arm = &c.arm, arm_ok = c.arm_ok;
      bus_.set(g.tau_c, c.command.tau_J);
      bus_.set(g.wrench_raw, c.ft.S_F);
      bus_.set(g.wrench, c.H_F);
      bus_.set(g.controller_mode, static_cast<double>(st.output().mode));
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
    bus_.set(g.palm_pose, poseVector(s.X_WS.inverse() * world_->pose(s.hand_body)));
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
      if (up && avatar_[idx(side)]) age = avatar_[idx(side)]->cycle().command_age;
      if (!up && operator_[idx(side)]) age = operator_[idx(side)]->cycle().down_age;
      if (std::isfinite(age)) delay = std::max(delay, age);
    }
    bus_.set(l.sent, sent);
    bus_.set(l.delivered, delivered);
    bus_.set(l.lost, lost);
    bus_.set(l.delay, delay);
    const std::size_t u = static_cast<std::size_t>(up);
    bus_.set(l.outage, now >= outage_from_[u] && now < outage_until_[u] ? 1.0 : 0.0);
  }
}

void Bench::checkConditions(TimeNs now) noexcept {
  for (EventState& e : events_) {
    if (e.fired || e.edge_seen || !e.event->when) continue;
    const scenario::SignalCondition& c = *e.event->when;
    const double v = bus_.component(e.signal, c.component);
    const bool holds = !std::isnan(v) && (c.comparison == scenario::SignalCondition::Comparison::kAbove
                                              ? v > c.threshold
                                              : v < c.threshold);
    if (holds && !e.was_true) {
      e.edge_seen = true;
      e.fire_at = now + toNs(e.event->delay);
      if (e.event->delay <= 0.0) fire(e, now);
    }
    e.was_true = holds;
  }
}

void Bench::observe(TimeNs now) noexcept {
  obs_.t = static_cast<double>(now) * 1e-9;
  for (std::size_t i = 0; i < 4; ++i) {
    ArmObservation& a = obs_.arms[i];
    const ArmSlot* s = slots_[i].get();
    a.present = s != nullptr;
    if (!s) continue;
    a.limits = s->limits;
    a.X_SH = s->X_WS.inverse() * world_->pose(s->hand_body);
    if (s->station == Station::kOperator && operator_[idx(s->side)]) {
      const OperatorCycle& c = operator_[idx(s->side)]->cycle();
      a.state_valid = c.arm_ok;
      a.state = c.arm;
      a.mode = c.arm.robot_mode;
      a.teleop = c.arm.robot_mode == controllers::RobotMode::kMove;
      a.tau_d = c.command.tau_J;
      a.wrote = c.arm_ok && c.arm.robot_mode == controllers::RobotMode::kMove;
      // The rendered force: the force part of the avatar wrench that tau_h = J^T F renders.
      const double gain = operator_[idx(s->side)]->config().arm.feedback_gain;
      obs_.rendered_force[idx(s->side)] =
          c.rendering ? gain * c.H_F_avatar.head<3>().norm() : 0.0;
      obs_.glove_present[idx(s->side)] = c.glove_ok;
      obs_.brake_engaged[idx(s->side)] = c.glove.brake_engaged;
    } else if (s->station == Station::kAvatar && avatar_[idx(s->side)]) {
      const AvatarSideStation& st = *avatar_[idx(s->side)];
      const AvatarCycle& c = st.cycle();
      a.state_valid = c.arm_ok;
      a.state = c.arm;
      a.mode = c.arm.robot_mode;
      a.teleop = st.output().mode == controllers::AvatarArmMode::kTeleop;
      a.has_goal = c.command_received;
      a.X_SH_d = s->X_WS.inverse() * s->X_WR * c.X_RH_d;
      a.tau_d = c.command.tau_J;
      a.wrote = c.wrote;
      obs_.avatar_palm_W[idx(s->side)] = world_->pose(s->hand_body);
    }
  }
  for (std::size_t i = 0; i < object_ids_.size(); ++i) obs_.objects_W[i] = world_->pose(object_ids_[i]);
  for (auto& c : criteria_) c->observe(obs_);
}

void Bench::record(std::uint64_t tick, TimeNs now) noexcept {
  if (!recorder_) return;
  for (std::size_t i = 0; i < record_handles_.size(); ++i) {
    if (tick % record_period_[i] != 0) continue;
    (void)recorder_->record(record_handles_[i], now,
                            bus_.values(SignalId{static_cast<int>(i)}));
  }
}

std::vector<CriterionResult> Bench::finish(bool completed) {
  std::vector<CriterionResult> out;
  for (auto& c : criteria_) out.push_back(c->finish(obs_, completed));
  return out;
}

void Bench::run(const RunOptions& options, ScenarioResult& result) {
  if (!options.record_dir.empty()) {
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
      record_handles_.push_back(recorder_->addSignal(info.name, info.size, info.unit, info.description));
    }
    result.recording = path;
  }
  observer_ = options.observer;
  if (observer_) observer_->onStart(sc_, *world_, bus_);
  const std::uint64_t ticks = static_cast<std::uint64_t>(std::llround(sc_.duration * 1000.0));
  std::unique_ptr<runtime::Pacer> pacer;
  if (options.realtime > 0.0) {
    pacer = std::make_unique<runtime::Pacer>(kCycleNs, options.realtime);
    pacer->start();
  }
  // Emulator faults (tests): resolved to the emulators of this run before it starts.
  struct PendingFault {
    drivers::rdt::RdtEmulator* rdt{nullptr};
    drivers::smp::SmpEmulator* smp{nullptr};
    RunOptions::EmulatorFault::Kind kind{};
    TimeNs at{0};
    bool done{false};
  };
  std::vector<PendingFault> faults;
  for (const RunOptions::EmulatorFault& f : options.emulator_faults) {
    PendingFault p{nullptr, nullptr, f.kind, toNs(f.at_s), false};
    for (const auto& sp : slots_) {
      if (!sp) continue;
      const std::string prefix =
          std::string(scenario::toString(sp->station)) + "/" + scenario::toString(sp->side) + "/";
      if (f.device == prefix + "ft") p.rdt = sp->ft_emulator.get();
      if (f.device == prefix + "hand") p.smp = sp->hand_emulator.get();
    }
    if (!p.rdt && !p.smp) {
      throw SetupError("emulator fault: '" + f.device + "' is not emulated in this run");
    }
    faults.push_back(p);
  }
  // The emulators' clock follows the simulation from here on; records and states of t = 0 go
  // out before the first cycle reads them.
  const bool emulated = !emulators_.empty();
  emulators_.startRun();
  if (emulated) emulators_.pump(world_->time());
  for (std::uint64_t k = 0; k < ticks; ++k) {
    if (options.stop && options.stop()) {
      result.error = "interrupted by a signal at t = " + std::to_string(static_cast<double>(k) * 1e-3) + " s";
      break;
    }
    if (pacer) (void)pacer->waitNext();
    const TimeNs now = world_->time();
    for (PendingFault& f : faults) {
      if (f.done || now < f.at) continue;
      f.done = true;
      const bool silent = f.kind == RunOptions::EmulatorFault::Kind::kSilent;
      if (f.rdt) silent ? f.rdt->setSilent(true) : f.rdt->stop();
      if (f.smp) silent ? f.smp->setSilent(true) : f.smp->stop();
    }
    cycle(now);
    if (observer_) observer_->onCycle(static_cast<double>(now) * 1e-9, bus_);
    record(k, now);
    if (emulated) emulators_.pumpCommands(now);  // the cycle's commands reach the sim devices
    world_->step();
    if (emulated) emulators_.pump(world_->time());  // the new instant's records and states
    result.simulated_s = static_cast<double>(k + 1) * 1e-3;
    if (options.progress && (k + 1) % 1000 == 0) options.progress(result.simulated_s);
  }
  if (pacer) {
    const runtime::JitterStats& j = pacer->stats();
    result.figures.push_back({"pacing_max_late", static_cast<double>(j.max_late) * 1e-9, "s"});
    result.figures.push_back({"pacing_rms_late", j.rmsLate() * 1e-9, "s"});
    result.figures.push_back({"pacing_overruns", static_cast<double>(j.overruns), "cycles"});
  }
  if (recorder_ && !recorder_->close()) {
    if (result.error.empty()) result.error = "recording: " + recorder_->error();
  }
  wireFigures(result);
  for (Side side : scenario::kSides) {
    const auto& u = up_[idx(side)]->counters();
    const auto& d = down_[idx(side)]->counters();
    const std::string sd = scenario::toString(side);
    result.figures.push_back({"link_up_" + sd + "_delivered", static_cast<double>(u.delivered), "messages"});
    result.figures.push_back({"link_down_" + sd + "_delivered", static_cast<double>(d.delivered), "messages"});
  }
}

void Bench::wireFigures(ScenarioResult& result) const {
  // What went over the real wires (real or emulated devices): proof that the driver ran, and
  // any trouble it counted.
  for (const auto& sp : slots_) {
    if (!sp) continue;
    const std::string p =
        "wire_" + std::string(scenario::toString(sp->station)) + "_" + scenario::toString(sp->side);
    if (const auto* rdt = dynamic_cast<const drivers::RdtFtSensor*>(sp->real_ft.get())) {
      const drivers::RdtCounters& c = rdt->counters();
      result.figures.push_back({p + "_ft_records", static_cast<double>(c.received), "records"});
      result.figures.push_back({p + "_ft_lost", static_cast<double>(c.lost), "records"});
      result.figures.push_back(
          {p + "_ft_malformed", static_cast<double>(c.malformed + c.stale), "datagrams"});
      result.figures.push_back({p + "_ft_restarts", static_cast<double>(c.restarts), "requests"});
    }
    if (const auto* smp = dynamic_cast<const drivers::SmpHand*>(sp->real_hand.get())) {
      const drivers::SmpCounters& c = smp->counters();
      result.figures.push_back({p + "_hand_states", static_cast<double>(c.states), "states"});
      result.figures.push_back({p + "_hand_moves", static_cast<double>(c.move_replies), "replies"});
      result.figures.push_back({p + "_hand_restarts", static_cast<double>(c.restarts), "requests"});
    }
  }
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
    bench = std::make_unique<Bench>(scenario, result.seed, BenchMode::kRun, options.emulate);
    bench->run(options, result);
    result.completed = result.error.empty();
  } catch (const std::exception& e) {
    result.error = e.what();
  }
  if (bench) result.criteria = bench->finish(result.completed);
  if (bench && options.observer) {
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

void checkRunnable(const scenario::Scenario& scenario, const RunOptions& options) {
  try {
    Bench bench(scenario, options.seed.value_or(scenario.seed), BenchMode::kCheck, options.emulate);
  } catch (const SetupError&) {
    throw;
  } catch (const std::exception& e) {
    throw SetupError(scenario.file.string() + ": " + e.what());
  }
}

}  // namespace hil::engine
