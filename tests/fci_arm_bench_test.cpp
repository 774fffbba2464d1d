// The arm bench routine self-clocked: the very routine `hil bench fci://HOST` runs on a machine
// with libfranka, here over the FCI driver compiled against the libfranka stand-in
// (tests/support/franka_shim/, a simulated Panda behind libfranka's C++ API; not FCI's wire
// protocol). The routine is the driver's CycleSink: libfranka's loop calls it once per state.
#include <gtest/gtest.h>

#include <sstream>

#include "drivers/fci/franka_api.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "hil/bench/arm_bench.hpp"
#include "tests/support/bench_output.hpp"
#include "tests/support/franka_shim/sim_robot.hpp"

namespace hil::test {
namespace {

constexpr const char* kAddress = "172.16.0.7";

struct FciBench {
  FciBench()
      : world(description()),
        sim_arm(world, "robot/panda", sim::SimArmConfig{}),
        robot(world, sim_arm),
        arm("bench/fci", drivers::fci::FciArmConfig{std::string("fci://") + kAddress, {}}) {
    robot.registerAt(kAddress);
  }
  static sim::WorldDescription description() {
    sim::WorldDescription d;
    sim::AssemblyDescription a;
    a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
    d.assemblies.push_back(a);
    return d;
  }
  int run(const bench::ArmBenchOptions& o) {
    return bench::runArmBench(arm, std::string("fci://") + kAddress, o, 0, {}, {}, out, err);
  }
  sim::World world;
  sim::SimArm sim_arm;
  franka_shim::SimRobot robot;
  drivers::fci::FciArm arm;
  std::ostringstream out;
  std::ostringstream err;
};

TEST(FciArmBench, ReadOnlyInsideLibfrankasLoop) {
  FciBench b;
  bench::ArmBenchOptions o;
  o.duration_s = 0.3;
  ASSERT_EQ(b.run(o), 0) << b.out.str() << b.err.str();
  const std::string text = b.out.str();
  // Every state is one 1 ms packet; libfranka stamps in whole milliseconds.
  EXPECT_NEAR(benchField(text, "stamp_rate_hz", ""), 1000.0, 1e-6);
  EXPECT_EQ(benchField(text, "stamp_interval_ms", "missing"), 0.0);
  // Read-only: the driver never started a motion.
  EXPECT_EQ(b.arm.diagnostics().control_loops, 0u);
  EXPECT_NEAR(benchField(text, "joint 4", "margin_min_rad"), 0.715606, 1e-4);
}

TEST(FciArmBench, TheSwingThroughTheDriver) {
  FciBench b;
  bench::ArmBenchOptions o;
  o.duration_s = 0.1;
  o.move = true;
  ASSERT_EQ(b.run(o), 0) << b.out.str() << b.err.str();
  const std::string text = b.out.str();
  EXPECT_NE(text.find("move_end completed"), std::string::npos) << text;
  EXPECT_EQ(b.arm.diagnostics().control_loops, 1u);  // one motion, ended by motion_finished
  EXPECT_EQ(b.arm.diagnostics().aborted_motions, 0u);
  EXPECT_NEAR(benchField(text, "move_reached_rad", "max"), 0.05, 1e-3);
  EXPECT_NEAR(benchField(text, "move_reached_rad", "min"), -0.05, 1e-3);
  EXPECT_LT(benchField(text, "move_tracking_error_rad", "max_abs"), 1e-3);
}

}  // namespace
}  // namespace hil::test
