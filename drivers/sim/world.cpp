// World: the API that is not construction (world_build.cpp, world_urdf.cpp) or a readout
// (world_visit.cpp): lookups, the step and the sensor's Newton-Euler of the hand, joint state
// and drives, poses and velocities, pushes.
#include "drivers/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include "drivers/sim/bullet/convert.hpp"
#include "drivers/sim/world_impl.hpp"

namespace hil::sim {

namespace {

using bullet::Brake;
using bullet::HardStop;
using bullet::SensingSolver;
using bullet::toBt;
using bullet::toEigen;
using bullet::VelocityCap;
using Eigen::Matrix3d;

}  // namespace

Vector7d pandaReadyPose() noexcept {
  constexpr double pi = std::numbers::pi;
  Vector7d q;
  q << 0.0, -pi / 4, 0.0, -3 * pi / 4, 0.0, pi / 2, pi / 4;
  return q;
}

// --- the step's helpers: `inline` as they were when defined in the class, so that step(),
// pose() and the velocities inline them as they did then ---

inline void World::Impl::handVelocity_W(const ArmEntry& arm, const Matrix3d& R_WH, Vector3d& v_W,
                                        Vector3d& w_W) const noexcept {
  std::array<btVector3, kArmJoints + 2> omega, vel;  // base + 7 links + hand, in link frames
  arm.mb->compTreeLinkVelocities(omega.data(), vel.data());
  const auto i = static_cast<std::size_t>(arm.hand_link + 1);
  v_W = R_WH * toEigen(vel[i]);
  w_W = R_WH * toEigen(omega[i]);
}

inline void World::Impl::beginSensorStep(ArmEntry& a) noexcept {
  a.ext_f = a.ext_f_next;
  a.ext_m_O = a.ext_m_O_next;
  a.ext_f_next.setZero();
  a.ext_m_O_next.setZero();
  a.sensor_terms.valid = false;
  if (!a.sensor_wanted) return;
  a.X_WH0 = linkFrame_W(a, a.hand_link);
  handVelocity_W(a, a.X_WH0.linear(), a.v0_W, a.w0_W);
  SensingSolver::Watch& w = solver.watches[static_cast<std::size_t>(a.watch)];
  w.on = true;
  w.f.setZero();
  w.m_O.setZero();
  w.rows = 0;
  solver.any_on = true;
}

inline void World::Impl::endSensorStep(ArmEntry& a) noexcept {
  SensingSolver::Watch& w = solver.watches[static_cast<std::size_t>(a.watch)];
  const bool wanted = a.sensor_wanted;
  a.sensor_wanted = false;
  w.on = false;
  if (!wanted) {
    a.sensor_W_F.setZero();
    return;
  }
  const Isometry3d X_WH1 = linkFrame_W(a, a.hand_link);
  Vector3d v1, w1;
  handVelocity_W(a, X_WH1.linear(), v1, w1);
  const double m = a.mb->getLinkMass(a.hand_link);
  const Matrix3d& R = a.X_WH0.linear();
  const Matrix3d I_W = R * toEigen(a.mb->getLinkInertia(a.hand_link)).asDiagonal() * R.transpose();
  World::SensorWrenchTerms& t = a.sensor_terms;
  t.valid = true;
  t.mass = m;
  t.com_W = a.X_WH0.translation();
  t.sensor_W = (a.X_WH0 * a.X_HS).translation();
  t.a_com_W = (v1 - a.v0_W) / kStepS;
  t.omega_W = a.w0_W;
  t.alpha_W = (w1 - a.w0_W) / kStepS;
  const Vector3d& s = t.sensor_W;
  t.f_contact_W = toEigen(w.f) / kStepS;
  t.m_contact_W = toEigen(w.m_O) / kStepS - s.cross(t.f_contact_W);
  t.f_external_W = a.ext_f;
  t.m_external_W = a.ext_m_O - s.cross(a.ext_f);
  t.contact_rows = w.rows;
  // What acts on H: gravity at c, contacts, pushes, and the sensor's wrench (-F, -M about s).
  // Momentum: m a_c = m g + f_c + f_e - F; about s: (c - s) x m a_c + I alpha + w x I w =
  // (c - s) x m g + m_c + m_e - M.
  const Vector3d mg_minus_ma = m * (desc.gravity_W - t.a_com_W);
  a.sensor_W_F.head<3>() = mg_minus_ma + t.f_contact_W + t.f_external_W;
  a.sensor_W_F.tail<3>() = (t.com_W - s).cross(mg_minus_ma) + t.m_contact_W + t.m_external_W -
                           (I_W * t.alpha_W + t.omega_W.cross(I_W * t.omega_W));
}

inline Isometry3d World::Impl::linkFrame_W(const ArmEntry& arm, int link) const noexcept {
  if (link < 0) return arm.info.X_WO;
  const btMultiBody& mb = *arm.mb;
  // The collider sits at the link frame and Bullet moves it after every step (and
  // setArmState does too): reading it saves walking the chain.
  if (const btMultiBodyLinkCollider* col = mb.getLink(link).m_collider) {
    return toEigen(col->getWorldTransform());
  }
  Isometry3d X = Isometry3d::Identity();
  X.linear() = toEigen(mb.localFrameToWorld(link, btMatrix3x3::getIdentity()));
  X.translation() = toEigen(mb.localPosToWorld(link, btVector3(0, 0, 0)));
  return X;
}

// ---------------------------------------------------------------------------------------------

int World::armCount() const noexcept { return static_cast<int>(impl_->arms.size()); }

ArmId World::arm(std::string_view base_link) const {
  for (std::size_t i = 0; i < impl_->arms.size(); ++i) {
    const ArmInfo& info = impl_->arms[i].info;
    if (info.scope + info.base_link == base_link) return ArmId{static_cast<int>(i)};
  }
  throw WorldError("world: no arm with base link '" + std::string(base_link) + "'");
}

const ArmInfo& World::armInfo(ArmId arm) const {
  if (arm.index < 0 || arm.index >= armCount()) throw WorldError("world: invalid arm id");
  return impl_->arms[static_cast<std::size_t>(arm.index)].info;
}

BodyId World::body(std::string_view name) const {
  for (std::size_t i = 0; i < impl_->bodies.size(); ++i) {
    if (impl_->bodies[i].name == name) return BodyId{static_cast<int>(i)};
  }
  throw WorldError("world: no link or object named '" + std::string(name) + "'");
}

bool World::hasBody(std::string_view name) const noexcept {
  return std::any_of(impl_->bodies.begin(), impl_->bodies.end(),
                     [&](const Impl::BodyEntry& b) { return b.name == name; });
}

double World::massBeyondSensor(ArmId arm) const {
  (void)armInfo(arm);
  return impl_->arms[static_cast<std::size_t>(arm.index)].mass_beyond_sensor;
}

void World::addStepHook(StepHook& hook) {
  if (std::find(impl_->hooks.begin(), impl_->hooks.end(), &hook) == impl_->hooks.end()) {
    impl_->hooks.push_back(&hook);
  }
}

void World::removeStepHook(StepHook& hook) noexcept {
  auto& h = impl_->hooks;
  h.erase(std::remove(h.begin(), h.end(), &hook), h.end());
}

void World::setArmState(ArmId arm, const Vector7d& q, const Vector7d& dq) {
  (void)armInfo(arm);
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    a.mb->setJointPos(i, q[i]);
    a.mb->setJointVel(i, dq[i]);
  }
  impl_->syncColliders(a);
}

void World::setObjectPose(BodyId object, const Isometry3d& X_WB) {
  if (object.index < 0 || object.index >= static_cast<int>(impl_->bodies.size())) {
    throw WorldError("world: invalid body id");
  }
  Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(object.index)];
  if (!b.rigid) throw WorldError("world: '" + b.name + "' is not a dynamic object");
  b.rigid->setWorldTransform(toBt(X_WB));
  if (b.kinematic) return;  // Bullet derives its velocity from the displacement
  b.rigid->setLinearVelocity(btVector3(0, 0, 0));
  b.rigid->setAngularVelocity(btVector3(0, 0, 0));
  b.rigid->activate(true);  // a sleeping object would not be moved
}

void World::step() noexcept {
  Impl& w = *impl_;
  const TimeNs t_end = w.time + kStepNs;
  for (StepHook* h : w.hooks) h->beforeStep(t_end);
  for (Impl::ArmEntry& a : w.arms) {
    for (int i = 0; i < kArmJoints; ++i) {
      const double q = a.mb->getJointPos(i), dq = a.mb->getJointVel(i);
      // URDF <dynamics damping>: viscous loss inside the joint, before the link-side sensor.
      a.mb->addJointTorque(i, a.tau_next[i] - a.info.damping[i] * dq);
      // A stop can only act if this step could reach it: 20 mrad plus ten steps at this speed.
      const double margin = 0.02 + 10.0 * std::abs(dq) * kStepS;
      a.limits[static_cast<std::size_t>(i)]->near =
          q - a.info.q_min[i] < margin || a.info.q_max[i] - q < margin;
      a.caps[static_cast<std::size_t>(i)]->prepare(dq);
      const auto j = static_cast<std::size_t>(i);
      w.setListed(a.limits[j], a.limit_listed[j], a.limits[j]->near);
      w.setListed(a.caps[j], a.cap_listed[j], a.caps[j]->near);
      w.setListed(a.brakes[j], a.brake_listed[j], a.brakes[j]->engaged);
    }
    a.tau_next.setZero();
    // The sensor's Newton-Euler needs the hand's velocities before the step; only on steps a
    // sensor samples (it asks in its beforeStep).
    if (a.hand_link >= 0) w.beginSensorStep(a);
  }
  if (w.solver.pad_count > 0) w.solver.clearPads();
  // maxSubSteps = 0: exactly one step of kStepS, no interpolation, no accumulator.
  w.world.stepSimulation(kStepS, 0, kStepS);
  w.solver.any_on = false;
  for (Impl::ArmEntry& a : w.arms) {
    if (a.hand_link >= 0) w.endSensorStep(a);
  }
  w.time = t_end;
  ++w.steps;
  for (StepHook* h : w.hooks) h->afterStep(t_end);
}

TimeNs World::time() const noexcept { return impl_->time; }
std::uint64_t World::stepCount() const noexcept { return impl_->steps; }
const Vector3d& World::gravity_W() const noexcept { return impl_->desc.gravity_W; }

void World::armJointState(ArmId arm, Vector7d& q, Vector7d& dq) const noexcept {
  const btMultiBody& mb = *impl_->arms[static_cast<std::size_t>(arm.index)].mb;
  for (int i = 0; i < kArmJoints; ++i) {
    q[i] = mb.getJointPos(i);
    dq[i] = mb.getJointVel(i);
  }
}

void World::setArmJointTorque(ArmId arm, const Vector7d& tau) noexcept {
  impl_->arms[static_cast<std::size_t>(arm.index)].tau_next = tau;
}

void World::setArmBrakes(ArmId arm, const Vector7d& max_torque) noexcept {
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    Brake& b = *a.brakes[static_cast<std::size_t>(i)];
    b.setMaxAppliedImpulse(std::abs(max_torque[i]) * kStepS);
    b.engaged = max_torque[i] != 0.0;
  }
  a.brake_max = max_torque.cwiseAbs();
}

void World::armBrakeTorque(ArmId arm, Vector7d& tau_brake) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    tau_brake[i] = a.brake_max[i] > 0.0
                       ? a.brakes[static_cast<std::size_t>(i)]->getAppliedImpulse(0) / kStepS
                       : 0.0;
  }
}

void World::armVelocityCapTorque(ArmId arm, Vector7d& tau_cap) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    VelocityCap& c = *a.caps[static_cast<std::size_t>(i)];
    tau_cap[i] = c.near ? c.getAppliedImpulse(0) / kStepS : 0.0;
  }
}

void World::armLimitTorque(ArmId arm, Vector7d& tau_limit) const noexcept {
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(arm.index)];
  for (int i = 0; i < kArmJoints; ++i) {
    // Row 0 pushes up from the lower stop, row 1 down from the upper one.
    HardStop& c = *a.limits[static_cast<std::size_t>(i)];
    tau_limit[i] = c.near ? (c.getAppliedImpulse(0) - c.getAppliedImpulse(1)) / kStepS : 0.0;
  }
}

Isometry3d World::pose(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  switch (b.kind) {
    case Impl::BodyKind::kStatic: return b.X_WL_static;
    case Impl::BodyKind::kObject: return toEigen(b.rigid->getWorldTransform());
    case Impl::BodyKind::kArmLink: {
      const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
      // Composed in Bullet's 3x4 form and converted once (engine and devices ask every cycle).
      if (b.link >= 0) {
        if (const btMultiBodyLinkCollider* col = a.mb->getLink(b.link).m_collider) {
          return toEigen(col->getWorldTransform() * b.bt_X_CL);
        }
      }
      return impl_->linkFrame_W(a, b.link) * b.X_CL;
    }
  }
  return Isometry3d::Identity();
}

namespace {
/// Linear velocity of `point` on a body moving with (v_com, omega) about its COM `com`.
Vector3d pointVelocity(const Vector3d& v_com, const Vector3d& omega, const Vector3d& com,
                       const Vector3d& point) {
  return v_com + omega.cross(point - com);
}
}  // namespace

Vector3d World::velocity(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  const Vector3d origin = pose(body).translation();
  if (b.kind == Impl::BodyKind::kObject) {
    return toEigen(
        b.rigid->getVelocityInLocalPoint(toBt(origin) - b.rigid->getCenterOfMassPosition()));
  }
  if (b.kind != Impl::BodyKind::kArmLink) return Vector3d::Zero();
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  std::array<btVector3, kArmJoints + 2> omega, vel;  // base + links, in link frames
  if (a.mb->getNumLinks() + 1 > static_cast<int>(omega.size())) return Vector3d::Zero();
  a.mb->compTreeLinkVelocities(omega.data(), vel.data());
  const Isometry3d X_WC = impl_->linkFrame_W(a, b.link);  // the Bullet body frame at its COM
  const auto i = static_cast<std::size_t>(b.link + 1);
  return pointVelocity(X_WC.linear() * toEigen(vel[i]), X_WC.linear() * toEigen(omega[i]),
                       X_WC.translation(), origin);
}

Vector3d World::angularVelocity(BodyId body) const noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) return toEigen(b.rigid->getAngularVelocity());
  if (b.kind != Impl::BodyKind::kArmLink) return Vector3d::Zero();
  const Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  std::array<btVector3, kArmJoints + 2> omega, vel;
  if (a.mb->getNumLinks() + 1 > static_cast<int>(omega.size())) return Vector3d::Zero();
  a.mb->compTreeLinkVelocities(omega.data(), vel.data());
  return impl_->linkFrame_W(a, b.link).linear() *
         toEigen(omega[static_cast<std::size_t>(b.link + 1)]);
}

void World::applyExternalTorque(BodyId body, const Vector3d& m_W) noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) {
    b.rigid->applyTorque(toBt(m_W));
    b.rigid->activate(true);  // a sleeping object would ignore it
    return;
  }
  if (b.kind != Impl::BodyKind::kArmLink || b.link < 0) return;
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  a.mb->addLinkTorque(b.link, toBt(m_W));
  if (b.link == a.hand_link) a.ext_m_O_next += m_W;  // a pure moment: the same about any point
}

void World::applyExternalForce(BodyId body, const Vector3d& f_W, const Vector3d& p_W) noexcept {
  const Impl::BodyEntry& b = impl_->bodies[static_cast<std::size_t>(body.index)];
  if (b.kind == Impl::BodyKind::kObject) {
    const btVector3 com = b.rigid->getCenterOfMassPosition();
    b.rigid->applyForce(toBt(f_W), toBt(p_W) - com);
    b.rigid->activate(true);  // a sleeping object would ignore it
    return;
  }
  if (b.kind != Impl::BodyKind::kArmLink || b.link < 0) return;  // static: nothing moves
  Impl::ArmEntry& a = impl_->arms[static_cast<std::size_t>(b.arm)];
  // btMultiBody takes a force at the link's COM (its frame origin) plus a torque, both in W.
  const Vector3d com_W = impl_->linkFrame_W(a, b.link).translation();
  a.mb->addLinkForce(b.link, toBt(f_W));
  a.mb->addLinkTorque(b.link, toBt(Vector3d((p_W - com_W).cross(f_W))));
  if (b.link == a.hand_link) {  // the sensor's Newton-Euler counts it
    a.ext_f_next += f_W;
    a.ext_m_O_next += p_W.cross(f_W);
  }
}

btMultiBodyDynamicsWorld& World::bulletWorld() noexcept { return impl_->world; }

}  // namespace hil::sim
