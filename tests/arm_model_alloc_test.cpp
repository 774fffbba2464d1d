// ArmModel's real-time calls allocate nothing once the model and its data are built. The
// counting allocator (tests/support/alloc_counter.cpp) sees malloc from C and C++ alike, so
// KDL's internals are covered too. Nothing is warmed up: the first call with a fresh data must
// already be clean.
#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "controllers/arm_model.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::controllers {
namespace {

ArmModel pandaFtHand() {
  return ArmModel::fromFile(std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf",
                            "panda_link0", "hand_frame");
}

// Runs `step` for a few different configurations (the data keeps the last q's kinematics, so a
// repeated q would not exercise the whole path) and returns the allocations it made.
template <typename Step>
std::size_t allocationsOf(Step&& step) {
  Vector7d q = (Vector7d() << 0.1, -0.4, 0.2, -2.0, 0.3, 1.6, 0.5).finished();
  std::size_t allocations = 0;
  {
    hil::test::AllocationCounter counter;
    for (int i = 0; i < 5; ++i) {
      q.array() += 0.01;
      step(q);
    }
    allocations = counter.allocations();
  }
  return allocations;
}

class ArmModelAlloc : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(hil::test::allocationCountingActive()); }
  const ArmModel model_ = pandaFtHand();
  ArmData data_ = model_.makeData();
  FrameId tip_ = model_.tipFrame();
  FrameId flange_ = model_.frame("panda_link8");
};

TEST_F(ArmModelAlloc, CounterSeesAnAllocation) {
  // Guard against a counter that proves nothing. The buffer's address escapes into a volatile,
  // so the compiler may not elide the allocation.
  static const char* volatile sink = nullptr;
  const std::size_t n = allocationsOf([](const Vector7d&) {
    const std::string s(100, 'x');
    sink = s.data();
  });
  EXPECT_GE(n, 5u);
  EXPECT_NE(sink, nullptr);
}

TEST_F(ArmModelAlloc, Pose) {
  Isometry3d X_OF;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { X_OF = model_.pose(data_, q, tip_); }), 0u);
  EXPECT_TRUE(X_OF.matrix().allFinite());
}

TEST_F(ArmModelAlloc, ZeroJacobian) {
  Jacobian O_J_F;
  EXPECT_EQ(
      allocationsOf([&](const Vector7d& q) { model_.zeroJacobian(data_, q, flange_, O_J_F); }), 0u);
  EXPECT_TRUE(O_J_F.allFinite());
}

TEST_F(ArmModelAlloc, BodyJacobian) {
  Jacobian F_J_F;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { model_.bodyJacobian(data_, q, tip_, F_J_F); }),
            0u);
  EXPECT_TRUE(F_J_F.allFinite());
}

TEST_F(ArmModelAlloc, Mass) {
  Matrix7d M;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { model_.mass(data_, q, M); }), 0u);
  EXPECT_TRUE(M.allFinite());
}

TEST_F(ArmModelAlloc, Coriolis) {
  Vector7d c;
  const Vector7d dq = Vector7d::Constant(0.5);
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { model_.coriolis(data_, q, dq, c); }), 0u);
  EXPECT_TRUE(c.allFinite());
}

TEST_F(ArmModelAlloc, Gravity) {
  Vector7d tau_g;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { model_.gravity(data_, q, tau_g); }), 0u);
  EXPECT_TRUE(tau_g.allFinite());
}

TEST_F(ArmModelAlloc, InverseDynamics) {
  Vector7d tau;
  const Vector7d dq = Vector7d::Constant(0.5);
  const Vector7d ddq = Vector7d::Constant(-1.0);
  EXPECT_EQ(
      allocationsOf([&](const Vector7d& q) { model_.inverseDynamics(data_, q, dq, ddq, tau); }),
      0u);
  EXPECT_TRUE(tau.allFinite());
}

TEST_F(ArmModelAlloc, DataOfAnotherModel) {
  // The refusal (NaN out) is on the real-time path too.
  const ArmModel other = pandaFtHand();
  ArmData other_data = other.makeData();
  Vector7d tau_g;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) { model_.gravity(other_data, q, tau_g); }), 0u);
  EXPECT_TRUE(tau_g.hasNaN());
}

TEST_F(ArmModelAlloc, IkStep) {
  const Isometry3d X_OF_d = model_.pose(data_, Vector7d::Constant(0.3), tip_);
  ArmData fresh = model_.makeData();
  Vector7d dq;
  EXPECT_EQ(
      allocationsOf([&](const Vector7d& q) { dq = model_.ikStep(fresh, q, X_OF_d, tip_, 0.01); }),
      0u);
  EXPECT_TRUE(dq.allFinite());
}

TEST_F(ArmModelAlloc, OneControlCycle) {
  // What a Cartesian impedance controller calls in one 1 kHz step.
  const Vector7d dq = Vector7d::Constant(0.2);
  Isometry3d X_OF;
  Jacobian O_J_F;
  Matrix7d M;
  Vector7d c;
  Vector7d tau_g;
  EXPECT_EQ(allocationsOf([&](const Vector7d& q) {
              X_OF = model_.pose(data_, q, tip_);
              model_.zeroJacobian(data_, q, tip_, O_J_F);
              model_.mass(data_, q, M);
              model_.coriolis(data_, q, dq, c);
              model_.gravity(data_, q, tau_g);
            }),
            0u);
  EXPECT_TRUE(X_OF.matrix().allFinite() && O_J_F.allFinite() && M.allFinite() && c.allFinite() &&
              tau_g.allFinite());
}

}  // namespace
}  // namespace hil::controllers
