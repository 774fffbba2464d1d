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

// --- what the wrist sensor and the arm are told about the load they carry ---------------------
//
// The assembly beyond the flange F is the sensor's own body (between F and the sensor frame S)
// and, beyond S, the tool: the hand (avatar) or the glove's adapter (operator).
//  - The stations compensate the sensor's reading for its bias and for the weight of the tool
//    beyond S: all the sensor feels of gravity (its own body is on the flange side of the
//    measurement). That is what a calibration file holds (hil calibrate-ft estimates it from
//    the sensor's own readings) and, without one, what the URDF mounts beyond S with zero bias:
//    a simulated sensor sees exactly the URDF's tool, so that is its perfect calibration.
//  - The arm carries everything beyond F, sensor body included: its gravity compensation
//    (FCI's setLoad, as the paper configures it) gets the calibrated tool plus the sensor's own
//    mass from the URDF, with centre of mass in F. The calibration measures no inertia: the
//    load's inertia is the URDF's, about the load's centre of mass.
// Without a calibration file nothing is sent: a simulated arm already carries its URDF's load
// (drivers/sim/sim_arm.hpp), and a real arm keeps what it was set to.

/// X_FS: the sensor frame in the flange frame, through the fixed joints between them.
Isometry3d flangeToSensor(const urdf::ModelInterface& model, const std::string& flange,
                          const std::string& sensor) {
  Isometry3d X = Isometry3d::Identity();
  for (urdf::LinkConstSharedPtr link = model.getLink(sensor); link && link->name != flange;
       link = link->getParent()) {
    if (!link->parent_joint) {
      throw SetupError(sensor + " is not beyond the flange " + flange + " in the arm's URDF");
    }
    const auto& o = link->parent_joint->parent_to_joint_origin_transform;
    Isometry3d X_PC = Isometry3d::Identity();
    X_PC.linear() = Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z)
                        .toRotationMatrix();
    X_PC.translation() = Vector3d(o.position.x, o.position.y, o.position.z);
    X = X_PC * X;
  }
  return X;
}

Vector3d toEigen(const KDL::Vector& v) { return Vector3d(v.x(), v.y(), v.z()); }

/// Everything beyond `link` (its own inertia excluded), in `link`'s frame.
KDL::RigidBodyInertia beyond(const urdf::ModelInterface& model, const std::string& link) {
  KDL::RigidBodyInertia I = KDL::RigidBodyInertia::Zero();
  const urdf::LinkConstSharedPtr l = model.getLink(link);
  if (!l) return I;
  for (const urdf::JointSharedPtr& j : l->child_joints) {
    I = I + controllers::toKdlFrame(j->parent_to_joint_origin_transform) *
                controllers::subtreeInertia(*model.getLink(j->child_link_name));
  }
  return I;
}

/// What the URDF mounts beyond the F/T sensor frame, with zero bias: what a perfect
/// calibration (hil calibrate-ft) of a simulated sensor would find.
controllers::FtCalibration calibrationFromUrdf(const urdf::ModelInterface& model,
                                               const std::string& sensor_link) {
  const KDL::RigidBodyInertia I_S = controllers::subtreeInertia(*model.getLink(sensor_link));
  controllers::FtCalibration cal;
  cal.mass = I_S.getMass();
  if (cal.mass > 0.0) cal.com_S = toEigen(I_S.getCOG());
  return cal;
}

controllers::FtCalibration calibrationFromFile(const scenario::FtCalibrationFile& f) {
  controllers::FtCalibration cal;
  cal.force_bias = Vector3d(f.force_bias[0], f.force_bias[1], f.force_bias[2]);
  cal.torque_bias = Vector3d(f.torque_bias[0], f.torque_bias[1], f.torque_bias[2]);
  cal.mass = f.mass;
  cal.com_S = Vector3d(f.com[0], f.com[1], f.com[2]);
  return cal;
}

/// The arm's load for a calibrated wrist (see above): the calibrated tool plus the sensor's body.
drivers::ArmLoad armLoad(const urdf::ModelInterface& model, const sim::ArmInfo& info,
                         const controllers::FtCalibration& cal) {
  const Isometry3d X_FS = flangeToSensor(model, info.flange_link, info.ft_sensor_frame);
  KDL::Frame kdl_X_FS;
  for (int r = 0; r < 3; ++r) {
    kdl_X_FS.p(r) = X_FS.translation()[r];
    for (int c = 0; c < 3; ++c) kdl_X_FS.M(r, c) = X_FS.linear()(r, c);
  }
  const KDL::RigidBodyInertia tool_urdf_F =
      kdl_X_FS * controllers::subtreeInertia(*model.getLink(info.ft_sensor_frame));
  const KDL::RigidBodyInertia sensor_body_F =
      beyond(model, info.flange_link) + (-1.0) * tool_urdf_F;
  // The tool as calibrated, with the URDF tool's inertia about its own centre of mass.
  const Vector3d F_c_tool = X_FS * cal.com_S;
  const double m_sensor = sensor_body_F.getMass();
  const double m = m_sensor + cal.mass;
  drivers::ArmLoad load;
  load.mass = m;
  if (m <= 0.0) return load;
  const Vector3d F_c_sensor =
      m_sensor > 0.0 ? toEigen(sensor_body_F.getCOG()) : Vector3d::Zero().eval();
  const Vector3d F_c = (m_sensor * F_c_sensor + cal.mass * F_c_tool) / m;
  // Inertias about F's origin add; then back to the load's centre of mass (parallel axes).
  const auto aboutOrigin = [](const KDL::RigidBodyInertia& I) {
    const KDL::RotationalInertia R = I.getRotationalInertia();
    Eigen::Matrix3d out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(r, c) = R.data[3 * r + c];
    return out;
  };
  const auto shift = [](double mass, const Vector3d& c) {
    return (mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose())).eval();
  };
  const double m_tool_urdf = tool_urdf_F.getMass();
  const Vector3d F_c_tool_urdf =
      m_tool_urdf > 0.0 ? toEigen(tool_urdf_F.getCOG()) : Vector3d::Zero().eval();
  const Eigen::Matrix3d I_tool_c = aboutOrigin(tool_urdf_F) - shift(m_tool_urdf, F_c_tool_urdf);
  const Eigen::Matrix3d I_O = aboutOrigin(sensor_body_F) + I_tool_c + shift(cal.mass, F_c_tool);
  const Eigen::Matrix3d I_c = I_O - shift(m, F_c);
  for (int i = 0; i < 3; ++i) load.F_x_Cload[static_cast<std::size_t>(i)] = F_c[i];
  Eigen::Map<Eigen::Matrix3d>(load.I_load.data()) = I_c;  // column-major, as libfranka's
  return load;
}

/// The arm's joint positions as the world starts them [rad].
Vector7d startPosture(const ArmSlot& s) {
  controllers::ArmState state;
  if (!s.arm->read(0, state).ok()) return sim::pandaReadyPose();
  return controllers::toVector(state.q);
}

}  // namespace

WorldBody Bench::findBody(const std::string& name) const noexcept {
  for (const auto& w : worlds_) {
    if (w->hasBody(name)) return {w.get(), w->body(name)};
  }
  return {};
}

namespace {

/// `find`: a body by name in whichever world has it (Bench::findBody).
template <typename Find>
WorldBody resolveBody(const Find& find, const scenario::Scenario& sc, const scenario::Event& e,
                      const std::string& name) {
  // `<station>/<side>/<link>`: the link `<side>_<link>` of that station's assembly; `palm` is
  // the palm centre frame (hand_frame). Anything else is an object of the world.
  const auto first = name.find('/');
  const auto second = first == std::string::npos ? first : name.find('/', first + 1);
  if (second != std::string::npos) {
    std::string link = name.substr(second + 1);
    if (link == "palm") link = "hand_frame";
    const std::string full =
        name.substr(0, first) + "/" + name.substr(first + 1, second - first - 1) + "_" + link;
    if (const WorldBody b = find(full); b.world) return b;
    throw SetupError(where(sc, e.where) + "no body '" + name + "' (looked for the link '" + full +
                     "' in the world)");
  }
  if (const WorldBody b = find(name); b.world) return b;
  throw SetupError(where(sc, e.where) + "no body or object '" + name + "' in the world");
}

}  // namespace

Bench::Bench(const scenario::Scenario& s, std::uint64_t seed, BenchMode mode, bool emulate,
             RunOptions::WorldLayout layout)
    : sc_(s), seed_(seed), mode_(mode), emulate_(emulate), layout_(layout) {
  build();
}

Bench::~Bench() { shutdownDevices(); }

std::size_t Bench::object(const std::string& name) {
  for (std::size_t i = 0; i < object_names_.size(); ++i) {
    if (object_names_[i] == name) return i;
  }
  const WorldBody b = findBody(name);
  if (!b.world) throw std::runtime_error("unknown object '" + name + "'");
  object_names_.push_back(name);
  object_ids_.push_back(b);
  obs_.objects_W.push_back(b.world->pose(b.id));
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
  // A world per station: what belongs to which is the world file's (sim::stationOf). A
  // station with nothing in the file gets no world. Built and stepped operator first.
  try {
    if (layout_ == RunOptions::WorldLayout::kShared) {
      worlds_.push_back(std::make_unique<sim::World>(world_desc_));
      world_of_.fill(worlds_.back().get());
    } else {
      for (const Station station : scenario::kStations) {
        const sim::WorldDescription d =
            sim::stationWorld(world_desc_, station == Station::kOperator ? sim::Station::kOperator
                                                                         : sim::Station::kAvatar);
        if (d.assemblies.empty() && d.objects.empty()) continue;
        worlds_.push_back(std::make_unique<sim::World>(d));
        world_of_[static_cast<std::size_t>(station)] = worlds_.back().get();
      }
      if (worlds_.empty()) worlds_.push_back(std::make_unique<sim::World>(world_desc_));
    }
  } catch (const sim::WorldError& e) {
    throw SetupError(e.what());
  }
  std::vector<const sim::World*> all;
  for (const auto& w : worlds_) all.push_back(w.get());
  view_ = sim::WorldView(std::move(all));
}

controllers::FtCalibration Bench::wristCalibration(ArmSlot& s, const sim::ArmInfo& info) {
  const urdf::ModelInterface& model = *urdfs_.at(info.urdf_path);
  const auto& file = sc_.stations.of(s.station).ft_calibration[idx(s.side)];
  if (!file) return calibrationFromUrdf(model, info.ft_sensor_frame);
  const controllers::FtCalibration cal = calibrationFromFile(*file);
  // The load goes to the arm now, at configure time: setLoad blocks on a real arm. A real arm
  // is configured only for the run (checkRunnable opens no device).
  if (s.sim_arm || mode_ == BenchMode::kRun) {
    try {
      // An emulated arm's robot answers over its wire only while its emulator is pumped (the
      // FCI server of --emulate: hil/devices/fci_emulated.hpp).
      const auto send = [&] { s.arm->setLoad(armLoad(model, info, cal)); };
      if (s.real_arm.emulator) {
        emulators_.runWhilePumping(send);
      } else {
        send();
      }
    } catch (const std::exception& e) {
      throw SetupError(where(sc_, file->where) + "the calibrated load (" + file->file.string() +
                       ") cannot go to the arm: " + e.what());
    }
  }
  return cal;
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
      const sim::ArmInfo& info = av->world->armInfo(av->arm_id);
      AvatarSideConfig cfg;
      cfg.rate_limit_from_state = av->arm->clocking() == drivers::Clocking::kSelf;
      if (av_opts.stiffness)
        cfg.arm.stiffness = Eigen::Map<const Vector6d>(av_opts.stiffness->data());
      if (av_opts.damping) cfg.arm.damping = Eigen::Map<const Vector6d>(av_opts.damping->data());
      if (av_opts.init_duration) cfg.arm.init_duration = *av_opts.init_duration;
      if (av_opts.stale_timeout) cfg.arm.stale_timeout = *av_opts.stale_timeout;
      if (av_opts.max_command_age) cfg.arm.max_command_age = *av_opts.max_command_age;
      if (av_opts.recovery_delay) cfg.arm.recovery_delay = *av_opts.recovery_delay;
      if (av_opts.recovery_retry) cfg.arm.recovery_retry = *av_opts.recovery_retry;
      cfg.sensor_link = info.ft_sensor_frame;
      cfg.hand_link = info.ee_link;
      // The elbow's null-space pull goes to the start posture: the pose the world file chose
      // as convenient for this mounting (the paper's q_n), not the floor-mounted Panda's.
      cfg.arm.q_nullspace = startPosture(*av);
      cfg.X_RA = av->X_WR.inverse() * av->X_WO;
      cfg.ft_calibration = wristCalibration(*av, info);
      cfg.hand_mapping = mapping;
      avatar_[idx(side)] =
          std::make_unique<AvatarSideStation>(*av->arm, *av->ft, av->hand.get(), av->model, cfg);
    }
    if (op) {
      const sim::ArmInfo& info = op->world->armInfo(op->arm_id);
      OperatorSideConfig cfg;
      cfg.rate_limit_from_state = op->arm->clocking() == drivers::Clocking::kSelf;
      cfg.sensor_link = info.ft_sensor_frame;
      cfg.hand_link = info.ee_link;
      cfg.arm.q_nullspace = startPosture(*op);
      cfg.arm.ft_calibration = wristCalibration(*op, info);
      if (op_opts.predictive_model) cfg.arm.predictive_model = *op_opts.predictive_model;
      if (op_opts.force_gain) cfg.arm.force_gain = *op_opts.force_gain;
      if (op_opts.feedback_gain) cfg.arm.feedback_gain = *op_opts.feedback_gain;
      if (op_opts.hand_feedback) cfg.hand_feedback = *op_opts.hand_feedback;
      if (op_opts.limit_avoidance_gain) {
        cfg.arm.operator_limits.beta_p *= *op_opts.limit_avoidance_gain;
        cfg.arm.operator_limits.beta_v *= *op_opts.limit_avoidance_gain;
        cfg.arm.operator_limits.tau_sat *= *op_opts.limit_avoidance_gain;  // at and past a limit
      }
      if (op_opts.limit_avoidance && !*op_opts.limit_avoidance) {
        // Off: no avoidance torque and no scaling of tau_cmd (zero-width activation bands).
        cfg.arm.operator_limits.beta_p = cfg.arm.operator_limits.beta_v = 0.0;
        cfg.arm.operator_limits.t_p = cfg.arm.operator_limits.t_v = 1e-12;
      }
      cfg.arm.X_RO = op->X_WR.inverse() * op->X_WO;
      cfg.hand_mapping = mapping;
      // The user study's modes (paper, "User Study"; scenarios/README.md, "Control modes").
      const scenario::OperatorSide& side_script = sc_.operator_script.sides[idx(side)];
      switch (side_script.input) {
        case scenario::OperatorInput::kHaptics: break;
        case scenario::OperatorInput::kNoHaptics:
          cfg.arm.feedback_gain = 0.0;  // no avatar wrench in tau_h
          cfg.hand_feedback = false;    // no glove brakes
          break;
        case scenario::OperatorInput::kVrController: {
          if (!av) {
            throw SetupError(where(sc_, {}) + "operator " + scenario::toString(side) +
                             ": a VR controller needs the avatar arm of its side");
          }
          if (cfg.rate_limit_from_state) {  // its own loop thread would race the world loop's input
            throw SetupError(where(sc_, {}) + "operator " + scenario::toString(side) +
                             ": a VR controller replaces the arm, which is a real fci:// one here");
          }
          cfg.vr_controller = true;
          cfg.vr_open = controllers::handPoseAtFlexion(mapping, {});
          const auto& f = side_script.closed;
          cfg.vr_closed = controllers::handPoseAtFlexion(mapping, {f[0], f[1], f[2], f[3], f[4]});
          break;
        }
      }
      std::string av_hand = info.ee_link;
      if (av) {
        av_hand = av->world->armInfo(av->arm_id).ee_link;
        cfg.arm.X_RA = av->X_WR.inverse() * av->X_WO;
        cfg.stale_timeout = avatar_[idx(side)]->config().arm.stale_timeout;
        cfg.max_data_age = avatar_[idx(side)]->config().arm.max_command_age;
      }
      cfg.avatar_hand_link = av_hand;
      operator_[idx(side)] = std::make_unique<OperatorSideStation>(
          *op->arm, *op->ft, op->glove.get(), op->model, av ? av->model : op->model, cfg);
      // The modelled person holds a handle the world's physics moves: the simulated arm's, or
      // an emulated arm's twin (--emulate). A real arm has a real person at its handle.
      // A VR controller is carried by the modelled hand whatever the arm is (it is not used).
      if (op->sim_arm || op->real_arm.twin || cfg.vr_controller) {
        const scenario::OperatorSide& script = sc_.operator_script.sides[idx(side)];
        const Isometry3d X_SH0 = op->X_WS.inverse() * op->world->pose(op->hand_body);
        try {
          human_[idx(side)] = std::make_unique<ModelledHuman>(script, X_SH0);
        } catch (const MotionFileError& e) {
          throw SetupError(e.what());
        }
        human_last_X_WH_[idx(side)] = op->world->pose(op->hand_body);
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
            st.body =
                resolveBody([this](const std::string& n) { return findBody(n); }, sc_, e, a.body);
          } else if constexpr (std::is_same_v<T, scenario::SpawnAction>) {
            st.body = findBody(a.object);
          } else if constexpr (std::is_same_v<T, scenario::MoveAction>) {
            st.body = findBody(a.object);
            if (!st.body.world) {
              throw SetupError(where(sc_, e.where) + "no object '" + a.object + "' to move");
            }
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
