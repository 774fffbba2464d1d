#include "drivers/sim/bullet/sensing_solver.hpp"

#include <cstddef>

#include <BulletCollision/NarrowPhaseCollision/btManifoldPoint.h>

namespace hil::sim::bullet {

void SensingSolver::reserveRows(int points, int dofs, int multibodies, int bodies) {
  m_multiBodyNonContactConstraints.reserve(kJointRows);
  m_multiBodyNormalContactConstraints.reserve(points);
  m_multiBodyFrictionContactConstraints.reserve(2 * points);
  m_multiBodyTorsionalFrictionContactConstraints.reserve(2 * points);
  m_multiBodySpinningFrictionContactConstraints.reserve(points);
  const int rows = kJointRows + 6 * points;
  m_data.m_jacobians.reserve(2 * dofs * rows);
  m_data.m_deltaVelocitiesUnitImpulse.reserve(2 * dofs * rows);
  m_data.m_deltaVelocities.reserve(dofs * (multibodies + 1));
  m_data.scratch_r.reserve(4 * dofs);
  m_data.scratch_v.reserve(4 * dofs);
  m_data.scratch_m.reserve(4 * dofs);
  m_tmpSolverBodyPool.reserve(bodies + 1);
  m_tmpSolverContactConstraintPool.reserve(points);
  m_tmpSolverContactFrictionConstraintPool.reserve(2 * points);
  m_tmpSolverContactRollingFrictionConstraintPool.reserve(3 * points);
  m_orderTmpConstraintPool.reserve(points);
  m_orderFrictionConstraintPool.reserve(2 * points);
}

btScalar SensingSolver::solveGroupCacheFriendlyFinish(btCollisionObject** bodies, int num_bodies,
                                                      const btContactSolverInfo& info) {
  // Before the base class: it leaves the rows alone, but this way nothing it may do later
  // can change what is read. Several islands or batches call this once each per step.
  if (any_on) {
    collect(m_multiBodyNormalContactConstraints);
    collect(m_multiBodyFrictionContactConstraints);
    collect(m_multiBodyTorsionalFrictionContactConstraints);
    collect(m_multiBodySpinningFrictionContactConstraints);
  }
  if (pad_count > 0) {
    collectPads(m_tmpSolverContactConstraintPool);
    collectPads(m_tmpSolverContactFrictionConstraintPool);
    collectPads(m_tmpSolverContactRollingFrictionConstraintPool);
  }
  return btMultiBodyConstraintSolver::solveGroupCacheFriendlyFinish(bodies, num_bodies, info);
}

// The private helpers are `inline` as they were when defined in the class: the compiler inlines
// them into solveGroupCacheFriendlyFinish as it did then.

// --- hands' contact sensing (SimHand): finger pads ---
/// Rigid-body rows (a pad never meets a multibody link: the pair filter drops those). A row
/// applies lambda m_contactNormal1 and the angular impulse lambda m_relpos1CrossNormal (about
/// the centre of mass) to body A, and the 2-terms to body B (setupContactConstraint,
/// setupFrictionConstraint, setupTorsionalFrictionConstraint: rolling rows have zero
/// normals and carry only the couple). Push impulses (split impulse) move positions, not
/// velocities: no force, not counted.
inline void SensingSolver::collectPads(const btConstraintArray& rows) noexcept {
  for (int r = 0; r < rows.size(); ++r) {
    const btSolverConstraint& c = rows[r];
    addPad(m_tmpSolverBodyPool[c.m_solverBodyIdA].m_originalBody, c.m_contactNormal1,
           c.m_relpos1CrossNormal, c.m_appliedImpulse);
    addPad(m_tmpSolverBodyPool[c.m_solverBodyIdB].m_originalBody, c.m_contactNormal2,
           c.m_relpos2CrossNormal, c.m_appliedImpulse);
  }
}

inline void SensingSolver::addPad(const btRigidBody* body, const btVector3& n,
                                  const btVector3& r_x_n, btScalar lambda) noexcept {
  if (!body) return;
  const int slot = body->getUserIndex3() - 1;
  if (slot < 0 || slot >= static_cast<int>(pads.size())) return;
  PadSum& s = pads[static_cast<std::size_t>(slot)];
  if (s.body != body) return;
  s.p += n * lambda;
  s.L += r_x_n * lambda;
}
// --- end hands' contact sensing ---

inline void SensingSolver::collect(const btMultiBodyConstraintArray& rows) {
  for (int r = 0; r < rows.size(); ++r) {
    const btMultiBodySolverConstraint& c = rows[r];
    for (Watch& w : watches) {
      if (!w.on) continue;
      if (c.m_multiBodyA == w.mb && c.m_linkA == w.link) add(w, c, true);
      if (c.m_multiBodyB == w.mb && c.m_linkB == w.link) add(w, c, false);
    }
  }
}

inline void SensingSolver::add(Watch& w, const btMultiBodySolverConstraint& c, bool side_a) {
  const btScalar lambda = c.m_appliedImpulse;
  const btVector3& n = side_a ? c.m_contactNormal1 : c.m_contactNormal2;
  ++w.rows;
  if (n.isZero()) {  // rolling or spinning friction: a couple about the row's axis
    w.m_O += (side_a ? c.m_relpos1CrossNormal : c.m_relpos2CrossNormal) * lambda;
    return;
  }
  // The Jacobian the solver used is the velocity of this point along n (fillContactJacobian).
  const auto* cp = static_cast<const btManifoldPoint*>(c.m_originalContactPoint);
  const btVector3& p = side_a ? cp->getPositionWorldOnA() : cp->getPositionWorldOnB();
  const btVector3 impulse = n * lambda;
  w.f += impulse;
  w.m_O += p.cross(impulse);
}

}  // namespace hil::sim::bullet
