// World: assemblies from URDF (urdfdom). Every `*panda_link0` subtree becomes a btMultiBody arm
// (links merged across fixed joints, the hand beyond the F/T sensor its own fixed link, hard
// stops, velocity caps and brakes per joint); every other link a static part.
#include <algorithm>
#include <fstream>
#include <sstream>
#include <utility>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <urdf_parser/urdf_parser.h>
#include <Eigen/Eigenvalues>

#include "drivers/sim/bullet/convert.hpp"
#include "drivers/sim/world_impl.hpp"

namespace hil::sim {

namespace {

using bullet::Brake;
using bullet::HardStop;
using bullet::toBt;
using bullet::toBtQuaternion;
using bullet::VelocityCap;
using Eigen::Matrix3d;

bool endsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

Isometry3d toIsometry(const urdf::Pose& pose) {
  double qx = 0, qy = 0, qz = 0, qw = 1;
  pose.rotation.getQuaternion(qx, qy, qz, qw);
  Isometry3d X = Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  X.translation() = Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

}  // namespace

/// One URDF link inside a rigid group, and its pose in the group's frame G.
struct World::Impl::GroupLink {
  const urdf::Link* link;
  Isometry3d X_GL;
};

/// Links rigidly joined (fixed joints) that become one Bullet body.
struct World::Impl::Group {
  std::vector<GroupLink> links;
  double mass{0.0};
  Isometry3d X_GC{Isometry3d::Identity()};       ///< COM principal frame C in the group frame G
  Vector3d principal_inertia{Vector3d::Zero()};  ///< about C, along C's axes [kg m^2]
};

/// Sums the links' inertias into G and diagonalises the tensor about the COM: btMultiBody takes
/// a diagonal inertia in the body's own frame, so the body frame is put there.
void World::Impl::computeGroupInertia(Group& g) {
  double m = 0.0;
  Vector3d mc = Vector3d::Zero();
  for (const GroupLink& gl : g.links) {
    const auto& in = gl.link->inertial;
    if (!in) continue;
    const Vector3d c_G = gl.X_GL * toIsometry(in->origin).translation();
    m += in->mass;
    mc += in->mass * c_G;
  }
  g.mass = m;
  if (m <= 0.0) return;
  const Vector3d com = mc / m;
  Matrix3d I = Matrix3d::Zero();
  for (const GroupLink& gl : g.links) {
    const auto& in = gl.link->inertial;
    if (!in) continue;
    const Isometry3d X_GI = gl.X_GL * toIsometry(in->origin);
    Matrix3d I_I;
    I_I << in->ixx, in->ixy, in->ixz, in->ixy, in->iyy, in->iyz, in->ixz, in->iyz, in->izz;
    const Vector3d d = X_GI.translation() - com;
    I += X_GI.linear() * I_I * X_GI.linear().transpose() +
         in->mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(I);
  Matrix3d V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);  // a rotation, not a reflection
  g.X_GC = Isometry3d::Identity();
  g.X_GC.linear() = V;
  g.X_GC.translation() = com;
  // Floor tiny principal moments: a point mass would make the articulated inertia singular.
  g.principal_inertia = eig.eigenvalues().cwiseMax(1e-7);
}

btCollisionShape* World::Impl::makeShape(const urdf::Geometry& geometry, std::string_view where) {
  std::unique_ptr<btCollisionShape> shape;
  switch (geometry.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(geometry);
      shape = std::make_unique<btBoxShape>(btVector3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2));
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(geometry);
      shape = std::make_unique<btCylinderShapeZ>(btVector3(c.radius, c.radius, c.length / 2));
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& s = static_cast<const urdf::Sphere&>(geometry);
      shape = std::make_unique<btSphereShape>(s.radius);
      break;
    }
    default:
      throw WorldError(std::string(where) +
                       ": only box, cylinder and sphere collisions are "
                       "simulated (meshes are not)");
  }
  shape->setMargin(desc.solver.collision_margin);
  shapes.push_back(std::move(shape));
  return shapes.back().get();
}

btCollisionShape* World::Impl::makeGroupShape(const Group& g, const Isometry3d& X_GC,
                                              std::string_view src) {
  auto compound = std::make_unique<btCompoundShape>(false);
  const Isometry3d X_CG = X_GC.inverse();
  for (const GroupLink& gl : g.links) {
    for (const auto& col : gl.link->collision_array) {
      if (!col || !col->geometry) continue;
      btCollisionShape* child =
          makeShape(*col->geometry, std::string(src) + ": link '" + gl.link->name + "'");
      compound->addChildShape(toBt(X_CG * gl.X_GL * toIsometry(col->origin)), child);
    }
  }
  if (compound->getNumChildShapes() == 0) return nullptr;
  compound->setMargin(desc.solver.collision_margin);
  shapes.push_back(std::move(compound));
  return shapes.back().get();
}

void World::Impl::addAssembly(const AssemblyDescription& a) {
  const std::string& src = a.urdf_path;
  const std::string scope = a.name.empty() ? std::string() : a.name + "/";
  std::ifstream in(a.urdf_path);
  if (!in) throw WorldError(src + ": cannot open URDF");
  std::stringstream text;
  text << in.rdbuf();
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text.str());
  if (!model) throw WorldError(src + ": malformed URDF");
  const urdf::Link* root = model->getRoot().get();
  if (!root) throw WorldError(src + ": URDF has no root link");

  // Poses of every link in W at zero joint positions, following joints from the root.
  std::vector<const urdf::Link*> arm_bases;
  std::vector<std::pair<const urdf::Link*, Isometry3d>> static_links;
  struct Walk {
    const urdf::Link* link;
    Isometry3d X_WL;
  };
  std::vector<Walk> stack{{root, a.X_WR}};
  while (!stack.empty()) {
    const Walk w = stack.back();
    stack.pop_back();
    if (endsWith(w.link->name, "panda_link0")) {
      arm_bases.push_back(w.link);
      addArm(*model, *w.link, w.X_WL, a, src, scope);
      continue;  // the arm's subtree belongs to the arm
    }
    static_links.emplace_back(w.link, w.X_WL);
    for (const auto& j : w.link->child_joints) {
      if (j->type != urdf::Joint::FIXED) {
        throw WorldError(src + ": joint '" + j->name +
                         "' moves but is not part of an arm; only fixed joints may connect "
                         "the static parts of an assembly");
      }
      const urdf::Link* child = model->getLink(j->child_link_name).get();
      stack.push_back({child, w.X_WL * toIsometry(j->parent_to_joint_origin_transform)});
    }
  }
  if (arm_bases.empty()) throw WorldError(src + ": no '*panda_link0' link, so no arm");
  for (const auto& [link, X_WL] : static_links) addStaticLink(*link, X_WL, a, src, scope);
}

void World::Impl::addStaticLink(const urdf::Link& link, const Isometry3d& X_WL,
                                const AssemblyDescription& a, std::string_view src,
                                const std::string& scope) {
  Group g;
  g.links.push_back({&link, Isometry3d::Identity()});
  BodyEntry e;
  e.name = scope + link.name;
  e.kind = BodyKind::kStatic;
  e.X_WL_static = X_WL;
  if (btCollisionShape* shape = makeGroupShape(g, Isometry3d::Identity(), src)) {
    e.object = addStaticObject(shape, X_WL, a.surface);
  }
  addBodyName(std::move(e), src);
}

void World::Impl::collect(const urdf::ModelInterface& model, const urdf::Link& link,
                          const Isometry3d& X_GL, Group& g, bool in_hand,
                          std::vector<std::pair<const urdf::Joint*, Isometry3d>>& movable,
                          const urdf::Link** sensor_frame, Isometry3d& X_GS) {
  g.links.push_back({&link, X_GL});
  const bool is_sensor = !in_hand && endsWith(link.name, "ft_sensor_frame");
  if (is_sensor) {
    *sensor_frame = &link;
    X_GS = X_GL;
    return;  // the subtree beyond the sensor is the hand; the caller collects it
  }
  for (const auto& j : link.child_joints) {
    const urdf::Link* child = model.getLink(j->child_link_name).get();
    const Isometry3d X_GJ = X_GL * toIsometry(j->parent_to_joint_origin_transform);
    // Beyond the sensor every joint is taken as fixed: the hands here are rigid stand-ins.
    if (!in_hand && j->type != urdf::Joint::FIXED) {
      movable.emplace_back(j.get(), X_GJ);
      continue;
    }
    collect(model, *child, X_GJ, g, in_hand, movable, sensor_frame, X_GS);
  }
}

void World::Impl::addArm(const urdf::ModelInterface& model, const urdf::Link& base,
                         const Isometry3d& X_WO, const AssemblyDescription& a,
                         const std::string& src, const std::string& scope) {
  ArmEntry arm;
  ArmInfo& info = arm.info;
  info.scope = scope;
  info.prefix = base.name.substr(0, base.name.size() - std::string_view("panda_link0").size());
  info.base_link = base.name;
  info.urdf_path = a.urdf_path;
  info.X_WO = X_WO;

  // Groups: 0 the base, 1..7 the moving links, then the hand beyond the sensor.
  std::vector<Group> groups(1);
  std::vector<const urdf::Joint*> joints;
  std::vector<Isometry3d> X_GpJ;  // joint frame in the parent group's frame
  const urdf::Link* sensor_frame = nullptr;
  Isometry3d X_GS = Isometry3d::Identity();  // sensor frame in its group (the last one)
  int sensor_group = -1;
  const urdf::Link* current = &base;
  for (int gi = 0;; ++gi) {
    std::vector<std::pair<const urdf::Joint*, Isometry3d>> movable;
    const urdf::Link* sf = nullptr;
    Isometry3d X_S = Isometry3d::Identity();
    collect(model, *current, Isometry3d::Identity(), groups[static_cast<std::size_t>(gi)], false,
            movable, &sf, X_S);
    if (sf) {
      sensor_frame = sf;
      X_GS = X_S;
      sensor_group = gi;
    }
    if (movable.empty()) break;
    if (movable.size() > 1) {
      throw WorldError(src + ": link '" + current->name + "' (arm '" + base.name +
                       "') has more than one moving child joint; an arm is a chain");
    }
    const urdf::Joint* j = movable.front().first;
    if (j->type != urdf::Joint::REVOLUTE) {
      throw WorldError(src + ": joint '" + j->name + "' of arm '" + base.name +
                       "' is not revolute");
    }
    joints.push_back(j);
    X_GpJ.push_back(movable.front().second);
    current = model.getLink(j->child_link_name).get();
    groups.emplace_back();
  }
  if (joints.size() != static_cast<std::size_t>(kArmJoints)) {
    throw WorldError(src + ": arm '" + base.name + "' has " + std::to_string(joints.size()) +
                     " revolute joints, expected 7");
  }
  if (sensor_frame && sensor_group != kArmJoints) {
    throw WorldError(src + ": '" + sensor_frame->name + "' must sit beyond the last joint");
  }
  Group hand;
  if (sensor_frame) {
    std::vector<std::pair<const urdf::Joint*, Isometry3d>> unused;
    const urdf::Link* none = nullptr;
    Isometry3d ignored;
    for (const auto& j : sensor_frame->child_joints) {
      collect(model, *model.getLink(j->child_link_name),
              toIsometry(j->parent_to_joint_origin_transform), hand, true, unused, &none, ignored);
    }
    computeGroupInertia(hand);
    if (hand.mass <= 0.0) hand.links.clear();  // nothing with mass beyond the sensor
    info.ft_sensor_frame = sensor_frame->name;
    arm.mass_beyond_sensor = hand.mass;
  }
  for (int i = 0; i < kArmJoints; ++i) {
    const urdf::Joint& j = *joints[static_cast<std::size_t>(i)];
    info.joint_names[static_cast<std::size_t>(i)] = j.name;
    if (!j.limits) throw WorldError(src + ": joint '" + j.name + "' has no <limit>");
    info.q_min[i] = j.limits->lower;
    info.q_max[i] = j.limits->upper;
    info.dq_max[i] = j.limits->velocity;
    info.tau_max[i] = j.limits->effort;
    info.damping[i] = j.dynamics ? j.dynamics->damping : 0.0;
  }
  const std::string flange = info.prefix + "panda_link8";
  info.flange_link = flange;
  info.ee_link = info.prefix + "hand_frame";
  bool has_flange = false, has_ee = false;
  for (const Group& g : groups) {
    for (const GroupLink& gl : g.links) {
      has_flange = has_flange || gl.link->name == flange;
      has_ee = has_ee || gl.link->name == info.ee_link;
    }
  }
  for (const GroupLink& gl : hand.links) has_ee = has_ee || gl.link->name == info.ee_link;
  if (!has_flange) info.flange_link = joints.back()->child_link_name;
  if (!has_ee) info.ee_link = info.flange_link;

  for (std::size_t i = 1; i < groups.size(); ++i) {
    computeGroupInertia(groups[i]);
    if (groups[i].mass <= 0.0) {
      throw WorldError(src + ": link '" + groups[i].links.front().link->name +
                       "' has no mass; a moving link of an arm needs an <inertial>");
    }
  }

  // The multibody: base frame = link0 frame (fixed, so its inertia never matters).
  const bool with_hand = !hand.links.empty();
  const int n_links = kArmJoints + (with_hand ? 1 : 0);
  auto mb = std::make_unique<btMultiBody>(n_links, 1.0, btVector3(1, 1, 1), true, false);
  mb->setBaseWorldTransform(toBt(X_WO));
  const auto X_GC = [&](std::size_t gi) -> const Isometry3d& { return groups[gi].X_GC; };
  for (int i = 0; i < kArmJoints; ++i) {
    const auto gi = static_cast<std::size_t>(i + 1);
    const Isometry3d& X_GpCp = i == 0 ? Isometry3d::Identity() : X_GC(gi - 1);
    const Isometry3d& X_GpJ_i = X_GpJ[static_cast<std::size_t>(i)];  // child frame G at q = 0
    const Isometry3d& X_GC_i = X_GC(gi);
    const Matrix3d R_CCp =
        X_GC_i.linear().transpose() * X_GpJ_i.linear().transpose() * X_GpCp.linear();
    const urdf::Vector3& ax = joints[static_cast<std::size_t>(i)]->axis;
    const Vector3d axis_C = X_GC_i.linear().transpose() * Vector3d(ax.x, ax.y, ax.z).normalized();
    const Vector3d e_Cp = X_GpCp.inverse() * X_GpJ_i.translation();           // parent COM -> pivot
    const Vector3d d_C = X_GC_i.linear().transpose() * X_GC_i.translation();  // pivot -> COM
    mb->setupRevolute(i, groups[gi].mass, toBt(groups[gi].principal_inertia), i - 1,
                      toBtQuaternion(R_CCp), toBt(axis_C), toBt(e_Cp), toBt(d_C), true);
    mb->getLink(i).m_jointLowerLimit = info.q_min[i];
    mb->getLink(i).m_jointUpperLimit = info.q_max[i];
  }
  if (with_hand) {
    // The sensor as a fixed joint whose pivot is the sensor frame. Its reaction is not read
    // from Bullet (btMultiBodyJointFeedback is wrong under joint torques and motion in 3.24,
    // bullet3 #2966/#4451); sensorWrench_W balances the hand itself.
    const Isometry3d& X_GpCp = X_GC(kArmJoints);
    const Matrix3d R_CCp =
        hand.X_GC.linear().transpose() * X_GS.linear().transpose() * X_GpCp.linear();
    const Vector3d e_Cp = X_GpCp.inverse() * X_GS.translation();
    const Vector3d d_C = hand.X_GC.linear().transpose() * hand.X_GC.translation();
    mb->setupFixed(kArmJoints, hand.mass, toBt(hand.principal_inertia), kArmJoints - 1,
                   toBtQuaternion(R_CCp), toBt(e_Cp), toBt(d_C), true);
    arm.X_HS = hand.X_GC.inverse();  // the hand group's frame G is the sensor frame S
  }
  mb->finalizeMultiDof();
  // No artificial damping: the controller's model has none, so any would show as tau_ext.
  mb->setLinearDamping(0.0);
  mb->setAngularDamping(0.0);
  mb->setCanSleep(false);
  mb->setHasSelfCollision(desc.solver.self_collision);
  mb->setUseGyroTerm(true);

  const int arm_index = static_cast<int>(arms.size());
  world.addMultiBody(mb.get());

  // Colliders and names. Base: static (never pairs with the static torso it is bolted to).
  auto addCollider = [&](const Group& g, const Isometry3d& X_GCg, int link) {
    btCollisionShape* shape = makeGroupShape(g, X_GCg, src);
    if (!shape) return;
    auto col = std::make_unique<btMultiBodyLinkCollider>(mb.get(), link);
    col->setCollisionShape(shape);
    setSurface(*col, a.surface);
    if (link < 0) {
      col->setWorldTransform(toBt(X_WO));
      col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      world.addCollisionObject(col.get(), btBroadphaseProxy::StaticFilter,
                               btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      mb->setBaseCollider(col.get());
    } else {
      world.addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter,
                               btBroadphaseProxy::AllFilter);
      mb->getLink(link).m_collider = col.get();
    }
    objects.push_back(std::move(col));
  };
  addCollider(groups[0], Isometry3d::Identity(), -1);
  for (int i = 0; i < kArmJoints; ++i) {
    addCollider(groups[static_cast<std::size_t>(i + 1)], X_GC(static_cast<std::size_t>(i + 1)), i);
  }
  if (with_hand) addCollider(hand, hand.X_GC, kArmJoints);
  auto addNames = [&](const Group& g, const Isometry3d& X_GCg, int link) {
    for (const GroupLink& gl : g.links) {
      BodyEntry e;
      e.name = scope + gl.link->name;
      e.kind = BodyKind::kArmLink;
      e.arm = arm_index;
      e.link = link;
      e.X_CL = X_GCg.inverse() * gl.X_GL;
      e.bt_X_CL = toBt(e.X_CL);
      addBodyName(std::move(e), src);
    }
  };
  addNames(groups[0], Isometry3d::Identity(), -1);
  for (int i = 0; i < kArmJoints; ++i) {
    addNames(groups[static_cast<std::size_t>(i + 1)], X_GC(static_cast<std::size_t>(i + 1)), i);
  }
  if (with_hand) addNames(hand, hand.X_GC, kArmJoints);
  arm.hand_link = with_hand ? kArmJoints : -1;
  if (with_hand) {
    arm.watch = static_cast<int>(solver.watches.size());
    solver.watches.push_back({mb.get(), kArmJoints});
  }

  // Hard stops and brakes.
  for (int i = 0; i < kArmJoints; ++i) {
    auto limit = std::make_unique<HardStop>(mb.get(), i, info.q_min[i], info.q_max[i]);
    // A hard stop must hold whatever the motors do: bounded only far above tau_max * dt.
    limit->setMaxAppliedImpulse(1e3);
    world.addMultiBodyConstraint(limit.get());
    arm.limits[static_cast<std::size_t>(i)] = limit.get();
    arm.limit_listed[static_cast<std::size_t>(i)] = true;
    constraints.push_back(std::move(limit));
    auto cap =
        std::make_unique<VelocityCap>(mb.get(), i, info.dq_max[i], 2.0 * info.tau_max[i] * kStepS);
    world.addMultiBodyConstraint(cap.get());
    arm.caps[static_cast<std::size_t>(i)] = cap.get();
    arm.cap_listed[static_cast<std::size_t>(i)] = true;
    constraints.push_back(std::move(cap));
    auto brake = std::make_unique<Brake>(mb.get(), i, 0.0, 0.0);
    world.addMultiBodyConstraint(brake.get());
    arm.brakes[static_cast<std::size_t>(i)] = brake.get();
    arm.brake_listed[static_cast<std::size_t>(i)] = true;
    constraints.push_back(std::move(brake));
  }

  // Initial joint positions.
  Vector7d q0 = pandaReadyPose();
  for (const auto& [prefix, q] : a.initial_q) {
    if (prefix == info.prefix) q0 = q;
  }
  for (int i = 0; i < kArmJoints; ++i) {
    mb->setJointPos(i, std::clamp(q0[i], info.q_min[i], info.q_max[i]));
    mb->setJointVel(i, 0.0);
  }
  arm.mb = mb.get();
  multibodies.push_back(std::move(mb));
  arms.push_back(std::move(arm));
  syncColliders(arms.back());
}

}  // namespace hil::sim
