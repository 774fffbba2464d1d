// The F/T conformance suite (tests/ft_conformance.hpp) over the simulated wrist sensor: the
// same contract the RDT driver keeps against its emulator.
#include <memory>

#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/world.hpp"
#include "tests/ft_conformance.hpp"

namespace hil::test {
namespace {

using controllers::Vector3d;

// The fixture's hand beyond the sensor: 1.0 kg with its COM 0.06 m along the sensor's z
// (fixtures/urdf/panda_ft_hand.urdf; the same numbers tests/sim_ft_sensor_test.cpp uses).
constexpr double kHandMass = 1.0;
const Vector3d kHandCom_S(0.0, 0.0, 0.06);

sim::WorldDescription singleArm() {
  sim::WorldDescription d;
  sim::AssemblyDescription a;
  a.urdf_path = HIL_SOURCE_DIR "/fixtures/urdf/panda_ft_hand.urdf";
  d.assemblies.push_back(a);
  return d;
}

// The arm without a device stands on its brakes; the rig pushes the hand with the wrench it is
// asked for, at the sensor frame's origin (a force there plus a couple for the moment).
class SimFtRig final : public FtRig {
 public:
  SimFtRig() : world_(singleArm()), sensor_(world_, "sim/ft", {}) {
    hand_ = world_.body("hand_base");
    frame_ = world_.body("ft_sensor_frame");
  }
  drivers::FtSensor& sensor() override { return sensor_; }
  controllers::TimeNs now() override { return world_.time(); }
  void advance(controllers::TimeNs dt) override {
    for (controllers::TimeNs t = 0; t < dt; t += sim::kStepNs) {
      pushOnce();
      world_.step();
    }
  }
  Wrench apply(const Wrench& S_F) override {
    applied_ = S_F;
    // The braked hand also weighs on the sensor: m g_S and c x m g_S.
    const Eigen::Matrix3d R_SW = world_.pose(frame_).linear().transpose();
    const Vector3d weight_S = R_SW * Vector3d(0, 0, -9.81 * kHandMass);
    const Vector3d moment_S = kHandCom_S.cross(weight_S);
    return {S_F[0] + weight_S.x(), S_F[1] + weight_S.y(), S_F[2] + weight_S.z(),
            S_F[3] + moment_S.x(), S_F[4] + moment_S.y(), S_F[5] + moment_S.z()};
  }
  // Five standard deviations of the simulated noise (0.05 N, 0.002 Nm), plus a little for the
  // brakes' give under the push.
  Wrench tolerance() const override { return {0.3, 0.3, 0.3, 0.015, 0.015, 0.015}; }
  controllers::TimeNs settleTime() const override { return 150 * kMs; }  // 15 Hz: tau 10.6 ms
  void disconnect() override { sensor_.setStreaming(false); }
  void reconnect() override { sensor_.setStreaming(true); }
  controllers::TimeNs slack() const override { return 0; }  // simulated time: no scheduling

 private:
  void pushOnce() {
    const Eigen::Isometry3d X_WS = world_.pose(frame_);
    const Vector3d f_W = X_WS.linear() * Vector3d(applied_[0], applied_[1], applied_[2]);
    const Vector3d m_W = X_WS.linear() * Vector3d(applied_[3], applied_[4], applied_[5]);
    const Vector3d p_W = X_WS.translation();
    world_.applyExternalForce(hand_, f_W, p_W);
    if (m_W.norm() > 0.0) {
      // A couple: +f at p + d and -f at p - d with d perpendicular to m gives 2 d x f = m for
      // f = (m x d) / (2 |d|^2).
      Vector3d d = m_W.unitOrthogonal() * 0.05;
      const Vector3d f = m_W.cross(d) / (2.0 * d.squaredNorm());
      world_.applyExternalForce(hand_, f, p_W + d);
      world_.applyExternalForce(hand_, -f, p_W - d);
    }
  }

  sim::World world_;
  sim::SimFtSensor sensor_;
  sim::BodyId hand_;
  sim::BodyId frame_;
  Wrench applied_{};
};

struct SimFtRigFactory {
  static std::unique_ptr<FtRig> make() { return std::make_unique<SimFtRig>(); }
};

using Factories = ::testing::Types<SimFtRigFactory>;
INSTANTIATE_TYPED_TEST_SUITE_P(SimFtSensor, FtConformance, Factories);

}  // namespace
}  // namespace hil::test
