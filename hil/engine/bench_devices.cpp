// One arm slot's devices: the simulated ones from the world, the real ones from the device
// registry (hil/devices/registry.hpp), each behind its fault-injecting wrapper (faults.hpp).
#include <string>
#include <utility>

#include "hil/engine/bench.hpp"
#include "hil/runtime/rng.hpp"

namespace hil::engine {

namespace {

/// The registry's word for each binding key, as messages name the device.
const char* deviceWord(DeviceKind kind) noexcept { return scenario::toString(kind); }

/// "avatar/right": how messages and device names call a slot.
std::string slotName(const ArmSlot& s) {
  return std::string(scenario::toString(s.station)) + "/" + scenario::toString(s.side);
}

/// A seed for a simulated device's own noise, drawn from its stream.
double deviceSeed(std::uint64_t seed, std::uint64_t stream) {
  return runtime::Rng::stream(seed, stream).uniform() * 9.007199254740992e15;
}

}  // namespace

devices::DeviceContext Bench::deviceContext(const ArmSlot& s, DeviceKind kind,
                                            const std::string& uri) {
  const std::string name = slotName(s);
  devices::DeviceContext c;
  c.name = name + "/" + deviceWord(kind);
  c.uri = uri;
  c.what = sc_.file.string() + ": " + name + " " + deviceWord(kind) + " '" + uri + "'";
  c.open = mode_ == BenchMode::kRun;
  // What an emulated device's twin needs (factories without an emulator ignore it).
  c.world = s.world;
  c.emulators = &emulators_;
  return c;
}

devices::DeviceInstance Bench::makeReal(DeviceKind kind, const DeviceBinding& binding,
                                        const devices::DeviceContext& context) const {
  const devices::DeviceEntry* entry = devices::findDeviceForUri(binding.uri);
  if (!entry || entry->kind != kind) {
    // The parser refuses these; a scenario built in code might not have been parsed.
    throw SetupError(context.what + ": no " + deviceWord(kind) + " driver for this URI scheme (" +
                     deviceWord(kind) + "s take " + devices::schemeList(&kind) + ")");
  }
  try {
    return emulate_ ? entry->make_emulated(context) : entry->make_real(context);
  } catch (const devices::DeviceError& e) {
    throw SetupError(e.what());
  }
}

void Bench::buildSlot(Station station, Side side) {
  const std::string st = scenario::toString(station);
  const std::string sd = scenario::toString(side);
  const std::string base = st + "/" + sd + "_panda_link0";
  const DeviceBinding& arm_b = sc_.stations.binding(station, side, DeviceKind::kArm);
  if (!arm_b.present()) return;
  // A wrist sensor or a hand is mounted on its arm, so it is real exactly when its arm is, or
  // emulated from the same world with --emulate (its twin then moves with the simulated arm).
  // A real arm with a simulated sensor or hand the parser refuses; a glove is worn by a person
  // and may be real on a simulated operator arm.
  if (arm_b.simulated() && !emulate_) {
    for (const DeviceKind kind : {DeviceKind::kFt, DeviceKind::kHand}) {
      const DeviceBinding& b = sc_.stations.binding(station, side, kind);
      if (b.kind != DeviceBinding::Kind::kReal) continue;
      throw SetupError(where(sc_, b.where) + st + "/" + sd + " " + deviceWord(kind) + " '" + b.uri +
                       "' is real, but it is mounted on a simulated arm: a wrist sensor or a "
                       "hand is real exactly when its arm is. Run with --emulate (it is then "
                       "emulated from the same world), make the arm real, or make it sim");
    }
  }
  sim::World* world = worldOf(station);
  if (!world || !world->hasBody(base)) {
    throw SetupError(sc_.world.string() + ": the " + st + " station's world has no " + sd +
                     " arm ('" + base + "'), but the scenario's stations use it");
  }
  auto s = std::make_unique<ArmSlot>();
  s->station = station;
  s->side = side;
  s->world = world;
  s->arm_id = world->arm(base);
  const sim::ArmInfo& info = world->armInfo(s->arm_id);
  s->prefix = info.prefix;
  s->scope = info.scope;
  s->hand_body = world->body(info.scope + info.ee_link);
  s->X_WO = info.X_WO;
  s->limits = {info.q_min, info.q_max, info.dq_max, info.tau_max};
  urdf::ModelInterfaceSharedPtr& arm_urdf = urdfs_[info.urdf_path];
  if (!arm_urdf) arm_urdf = controllers::parseUrdfFile(info.urdf_path);
  s->model = std::make_shared<const controllers::ArmModel>(
      controllers::ArmModel::fromUrdf(*arm_urdf, info.urdf_path, info.base_link, info.ee_link));
  const std::string root = info.scope + "world";
  s->X_WS = world->hasBody(root) ? world->pose(world->body(root)) : Isometry3d::Identity();
  // The side's reference frame R: at the palm's start position, with the station's axes, so
  // that moving the operator's palm by d in its station moves the avatar's by d in its own.
  s->X_WR.linear() = s->X_WS.linear();
  s->X_WR.translation() = world->pose(s->hand_body).translation();

  const std::uint64_t dev = armIndex(station, side);
  s->arm_faults =
      std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev));
  s->ft_faults =
      std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 1));
  s->hand_faults =
      std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 2));
  s->glove_faults =
      std::make_unique<FaultState>(runtime::Rng::stream(seed_, kStreamFaults + 4 * dev + 3));

  buildArm(*s, base, *arm_urdf);
  buildFtSensor(*s, base);
  // The hand (avatar) or the glove (operator).
  if (station == Station::kAvatar) {
    buildHand(*s, base);
  } else {
    buildGlove(*s);
  }
  startDevices(*s);
  slots_[armIndex(station, side)] = std::move(s);
}

void Bench::buildArm(ArmSlot& s, const std::string& base, const urdf::ModelInterface& urdf) {
  const DeviceBinding& b = sc_.stations.binding(s.station, s.side, DeviceKind::kArm);
  // The simulated arm of this slot, as `sim` has it (an emulator's twin starts from it).
  sim::SimArmConfig cfg;
  cfg.base_link = base;
  cfg.link_friction = sc_.simulation.link_friction.value_or(scenario::kLinkFrictionDefault);
  cfg.model = std::make_shared<const controllers::ArmModel>(
      sim::SimArm::deviceModel(*s.world, s.arm_id, urdf));
  if (s.station == Station::kOperator) {
    // The operator pushes the handle on purpose: the operator arms' reflex thresholds are
    // set high (joint: the torque limits; Cartesian: 100 N, 30 Nm), as the operator station
    // configures the real arms, so only a real collision stops them.
    cfg.thresholds.upper_torque = {87, 87, 87, 87, 12, 12, 12};
    cfg.thresholds.lower_torque = {40, 40, 40, 40, 6, 6, 6};
    cfg.thresholds.upper_force = {100, 100, 100, 30, 30, 30};
    cfg.thresholds.lower_force = {50, 50, 50, 15, 15, 15};
  }
  s.thresholds = cfg.thresholds;
  drivers::Arm* arm = nullptr;
  if (b.simulated()) {
    const std::string name = slotName(s);
    s.sim_arm = std::make_unique<sim::SimArm>(*s.world, name + "/arm", cfg);
    arm = s.sim_arm.get();
  } else {
    devices::DeviceContext c = deviceContext(s, DeviceKind::kArm, b.uri);
    c.sim_arm = cfg;
    s.real_arm = makeReal(DeviceKind::kArm, b, c);
    arm = s.real_arm.arm;
    // A real arm (no emulated twin in this world): its links in the world follow its measured
    // joints (drivers/sim/kinematic_arm.hpp), so objects, hands and criteria see it.
    if (!s.real_arm.twin) s.kinematic = std::make_unique<sim::KinematicArm>(*s.world, s.arm_id);
  }
  s.arm = std::make_unique<FaultyArm>(*arm, *s.arm_faults);
}

void Bench::buildFtSensor(ArmSlot& s, const std::string& base) {
  const DeviceBinding& b = sc_.stations.binding(s.station, s.side, DeviceKind::kFt);
  const std::string name = slotName(s);
  if (!b.present()) {
    throw SetupError(sc_.file.string() + ": " + name +
                     " has an arm but no F/T sensor; the "
                     "controllers need the wrist sensor");
  }
  // The simulated sensor of this slot, as `sim` has it (an emulator's twin starts from it).
  sim::SimFtSensorConfig sim_cfg;
  sim_cfg.arm_base_link = base;
  sim_cfg.seed = deviceSeed(seed_, kStreamFtSensor + armIndex(s.station, s.side));
  drivers::FtSensor* ft = nullptr;
  if (b.simulated()) {
    s.sim_ft = std::make_unique<sim::SimFtSensor>(*s.world, name + "/ft", sim_cfg);
    ft = s.sim_ft.get();
  } else {
    devices::DeviceContext c = deviceContext(s, DeviceKind::kFt, b.uri);
    c.sim_ft = sim_cfg;
    s.real_ft = makeReal(DeviceKind::kFt, b, c);
    ft = s.real_ft.ft;
  }
  s.ft = std::make_unique<FaultyFtSensor>(*ft, *s.ft_faults);
}

void Bench::buildHand(ArmSlot& s, const std::string& base) {
  const DeviceBinding& b = sc_.stations.binding(s.station, s.side, DeviceKind::kHand);
  // The simulated right hand is an SVH, the left an SIH, as on the paper's avatar.
  sim::SimHandConfig sim_cfg;
  sim_cfg.kind =
      s.side == Side::kRight ? sim::SimHandConfig::Kind::kSvh : sim::SimHandConfig::Kind::kSih;
  sim_cfg.arm_base_link = base;
  sim_cfg.seed = deviceSeed(seed_, kStreamHand + armIndex(s.station, s.side));
  drivers::Hand* hand = nullptr;
  if (b.simulated()) {
    const std::string name = slotName(s);
    s.sim_hand = std::make_unique<sim::SimHand>(*s.world, name + "/hand", sim_cfg);
    hand = s.sim_hand.get();
  } else if (b.present()) {
    devices::DeviceContext c = deviceContext(s, DeviceKind::kHand, b.uri);
    c.sim_hand = sim_cfg;
    s.real_hand = makeReal(DeviceKind::kHand, b, c);
    hand = s.real_hand.hand;
  }
  if (hand) s.hand = std::make_unique<FaultyHand>(*hand, *s.hand_faults);
}

void Bench::buildGlove(ArmSlot& s) {
  const DeviceBinding& b = sc_.stations.binding(s.station, s.side, DeviceKind::kGlove);
  drivers::Glove* glove = nullptr;
  sim::SimGloveConfig cfg;
  cfg.seed = deviceSeed(seed_, kStreamGlove + armIndex(s.station, s.side));
  if (b.simulated()) {
    const std::string name = slotName(s);
    s.sim_glove = std::make_unique<sim::SimGlove>(*s.world, name + "/glove", cfg);
    glove = s.sim_glove.get();
    s.worn_glove = s.sim_glove.get();
  } else if (b.present()) {
    devices::DeviceContext c = deviceContext(s, DeviceKind::kGlove, b.uri);
    c.sim_glove = cfg;
    s.real_glove = makeReal(DeviceKind::kGlove, b, c);
    glove = s.real_glove.glove;
    s.worn_glove = dynamic_cast<sim::SimGlove*>(s.real_glove.twin.get());
  }
  if (glove) s.glove = std::make_unique<FaultyGlove>(*glove, *s.glove_faults);
}

void Bench::startDevices(ArmSlot& s) {
  // Simulated devices (and the simulated twins behind emulators) first, in the order the
  // world's step hooks are to run; then the real drivers, only to run (checkRunnable never
  // opens one).
  const auto simulated = [&](auto&& f) {
    if (s.sim_arm) f(static_cast<drivers::Device&>(*s.arm));
    if (s.real_arm.twin) f(*s.real_arm.twin);
    if (s.sim_ft) f(static_cast<drivers::Device&>(*s.ft));
    if (s.real_ft.twin) f(*s.real_ft.twin);
    if (s.sim_hand) f(static_cast<drivers::Device&>(*s.hand));
    if (s.real_hand.twin) f(*s.real_hand.twin);
    if (s.sim_glove) f(static_cast<drivers::Device&>(*s.glove));
    if (s.real_glove.twin) f(*s.real_glove.twin);
  };
  simulated([](drivers::Device& d) { d.configure(); });
  simulated([](drivers::Device& d) { d.activate(); });
  if (mode_ != BenchMode::kRun) return;
  if (s.real_arm.driver) openReal(*s.arm, s.real_arm.emulator != nullptr);
  if (s.real_ft.driver) openReal(*s.ft, s.real_ft.emulator != nullptr);
  if (s.real_hand.driver) openReal(*s.hand, s.real_hand.emulator != nullptr);
  if (s.real_glove.driver) openReal(*s.glove, s.real_glove.emulator != nullptr);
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

void Bench::shutdownDevices() noexcept {
  for (auto& s : slots_) {
    if (!s) continue;
    if (s->glove) s->glove->shutdown();
    if (s->hand) s->hand->shutdown();
    if (s->ft) s->ft->shutdown();
    if (s->arm) s->arm->shutdown();
  }
}

void Bench::wireFigures(ScenarioResult& result) const {
  // What went over the real wires (real or emulated devices): proof that the driver ran, and
  // any trouble it counted.
  std::vector<devices::WireFigure> figures;
  for (const auto& sp : slots_) {
    if (!sp) continue;
    const std::string p =
        "wire_" + std::string(scenario::toString(sp->station)) + "_" + scenario::toString(sp->side);
    const std::pair<DeviceKind, const devices::DeviceInstance*> real[] = {
        {DeviceKind::kArm, &sp->real_arm},
        {DeviceKind::kFt, &sp->real_ft},
        {DeviceKind::kHand, &sp->real_hand},
        {DeviceKind::kGlove, &sp->real_glove}};
    for (const auto& [kind, device] : real) {
      if (!device->driver) continue;
      const devices::DeviceEntry* entry =
          devices::findDeviceForUri(sc_.stations.binding(sp->station, sp->side, kind).uri);
      if (!entry || !entry->wire_figures) continue;
      figures.clear();
      entry->wire_figures(*device->driver, figures);
      for (const devices::WireFigure& f : figures) {
        result.figures.push_back({p + "_" + f.name, f.value, f.unit});
      }
    }
  }
}

}  // namespace hil::engine
