// The multibody constraint solver, also summing what its contact rows apply to the F/T sensors'
// hands and to the SimHands' finger pads; its row arrays sized once at construction. Private to
// hil::sim.
#pragma once

#include <vector>

#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>

namespace hil::sim::bullet {

/// The multibody solver, also summing the impulses of every contact row (normal, friction,
/// rolling, spinning) that acts on a watched link: the F/T sensor's hand. Read from the rows
/// rather than the manifold points: Bullet 3.24 does write m_appliedImpulse and
/// m_appliedImpulseLateral1/2 back to the points (the two sums agree to 1e-6 of the force,
/// tests/sim_ft_sensor_test.cpp), but not the rolling and spinning friction couples,
/// which are part of the hand's balance (about 1e-3 m x the normal force: ~3 % of the contact
/// moment of a hand pressed on a table). The rows carry exactly what the solver applied: impulse
/// lambda along m_contactNormal1 at the manifold point on A (rolling and spinning rows: a couple
/// lambda m_relpos1CrossNormal), and the opposite on B.
class SensingSolver final : public btMultiBodyConstraintSolver {
 public:
  struct Watch {
    const btMultiBody* mb{nullptr};
    int link{-1};
    bool on{false};          ///< collect in this step
    btVector3 f{0, 0, 0};    ///< sum of impulses on the link [N s], in W
    btVector3 m_O{0, 0, 0};  ///< their moment about W's origin [N m s]
    int rows{0};
  };
  std::vector<Watch> watches;  ///< one per arm with a hand; sized at construction
  bool any_on{false};

  // --- hands' contact sensing (SimHand): finger pads ---
  /// What the contacts applied to one finger pad (a kinematic rigid body a SimHand moves) in
  /// this step: the pad is part of the hand, so the hand passes it on to the arm.
  struct PadSum {
    btRigidBody* body{nullptr};  ///< null: free slot
    btVector3 p{0, 0, 0};        ///< impulse [N s], in W
    btVector3 L{0, 0, 0};        ///< its moment about the pad's centre (body origin) [N m s]
  };
  std::vector<PadSum> pads;  ///< slot = the body's userIndex3 - 1
  int pad_count{0};
  void clearPads() noexcept {
    for (PadSum& s : pads) s.p.setZero(), s.L.setZero();
  }
  // --- end hands' contact sensing ---

  /// Bullet's row arrays only grow (exactly to what a step needs, copying everything each
  /// time), to the most rows a step ever had: a contact on the loop would allocate. Sizes them
  /// for `points` contact points (multibody and rigid each: a normal, two friction, a spinning
  /// and two rolling rows per point) and kJointRows rows of limits, caps and brakes, each
  /// multibody row's Jacobian `dofs` long on both sides, `multibodies` multibodies and `bodies`
  /// rigid bodies. Construction only.
  static constexpr int kJointRows = 256;
  void reserveRows(int points, int dofs, int multibodies, int bodies);

  btScalar solveGroupCacheFriendlyFinish(btCollisionObject** bodies, int num_bodies,
                                         const btContactSolverInfo& info) override;

 private:
  void collectPads(const btConstraintArray& rows) noexcept;
  void addPad(const btRigidBody* body, const btVector3& n, const btVector3& r_x_n,
              btScalar lambda) noexcept;
  void collect(const btMultiBodyConstraintArray& rows);
  static void add(Watch& w, const btMultiBodySolverConstraint& c, bool side_a);
};

}  // namespace hil::sim::bullet
