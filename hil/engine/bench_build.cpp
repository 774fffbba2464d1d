// The bench's construction: the world (with parked objects for `spawn`), the stations and the
// link, the events (every name resolved) and the criteria. One slot's devices are built in
// bench_devices.cpp.
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <fstream>
#include <limits>
#include <sstream>
#include <variant>

#include "controllers/pose_math.hpp"
#include "hil/engine/bench.hpp"
#include "hil/runtime/rng.hpp"

namespace hil::engine {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

/// The arm's joint positions as the world starts them [rad].
Vector7d startPosture(const ArmSlot& s) {
  controllers::ArmState state;
  if (!s.arm->read(0, state).ok()) return sim::pandaReadyPose();
  return controllers::toVector(state.q);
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
    const std::string full =
        name.substr(0, first) + "/" + name.substr(first + 1, second - first - 1) + "_" + link;
    if (world.hasBody(full)) return world.body(full);
    throw SetupError(where(sc, e.where) + "no body '" + name + "' (looked for the link '" + full +
                     "' in the world)");
  }
  if (world.hasBody(name)) return world.body(name);
  throw SetupError(where(sc, e.where) + "no body or object '" + name + "' in the world");
}

}  // namespace

Bench::Bench(const scenario::Scenario& s, std::uint64_t seed, BenchMode mode, bool emulate)
    : sc_(s), seed_(seed), mode_(mode), emulate_(emulate) {
  build();
}

Bench::~Bench() { shutdownDevices(); }

std::size_t Bench::object(const std::string& name) {
  for (std::size_t i = 0; i < object_names_.size(); ++i) {
    if (object_names_[i] == name) return i;
  }
  if (!world_->hasBody(name)) throw std::runtime_error("unknown object '" + name + "'");
  object_names_.push_back(name);
  object_ids_.push_back(world_->body(name));
  obs_.objects_W.push_back(world_->pose(object_ids_.back()));
  return object_names_.size() - 1;
}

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
      cfg.rate_limit_from_state = av->arm->clocking() == drivers::Clocking::kSelf;
      if (av_opts.stiffness)
        cfg.arm.stiffness = Eigen::Map<const Vector6d>(av_opts.stiffness->data());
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
      cfg.rate_limit_from_state = op->arm->clocking() == drivers::Clocking::kSelf;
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
              if (!s.arm->userStopScriptable()) {
                throw SetupError(where(sc_, e.where) +
                                 "a user stop can only be scripted on a simulated arm (press "
                                 "the real one's button)");
              }
            });
          } else if constexpr (std::is_same_v<T, scenario::SensorFaultAction> ||
                               std::is_same_v<T, scenario::DeviceFaultAction> ||
                               std::is_same_v<T, scenario::ControllerStallAction>) {
            const scenario::DeviceRef ref = [&] {
              if constexpr (std::is_same_v<T, scenario::SensorFaultAction>)
                return a.sensor;
              else if constexpr (std::is_same_v<T, scenario::DeviceFaultAction>)
                return a.device;
              else
                return a.loop;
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

}  // namespace hil::engine
