// The arm bench routine's arithmetic with numbers worked out by hand (limit margins, stamp
// statistics, the swing profile), and the routine itself on a simulated Panda, bench-clocked and
// unpaced (no wall-clock timing is judged here; tests/cli/bench.sh runs it paced).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <sstream>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/bench/arm_bench.hpp"
#include "hil/bench/arm_bench_math.hpp"
#include "tests/support/bench_output.hpp"

namespace hil::test {
namespace {

using bench::jointLimitMargin;
using bench::LimitStatus;
using controllers::TimeNs;

constexpr double kPi = std::numbers::pi;

// ---- limit margins --------------------------------------------------------------------------

TEST(ArmBenchMath, MarginToTheNearerLimit) {
  // Joint 4 of the ready pose, q = -3 pi / 4 = -2.356194, limits [-3.0718, -0.0698]:
  // to the lower limit 0.715606, to the upper 2.286394; range 3.002, so 23.838 %.
  const auto m = jointLimitMargin(-3.0 * kPi / 4.0, -3.0718, -0.0698, 0.05);
  EXPECT_NEAR(m.to_lower_rad, 0.715606, 1e-6);
  EXPECT_NEAR(m.to_upper_rad, 2.286394, 1e-6);
  EXPECT_NEAR(m.margin_rad, 0.715606, 1e-6);
  EXPECT_FALSE(m.nearer_is_upper);
  EXPECT_NEAR(m.margin_fraction, 0.715606 / 3.002, 1e-6);
  EXPECT_EQ(m.status, LimitStatus::kOk);
  // Joint 7 at pi / 4, limits +-2.8973: nearer is the upper one, 2.111902 away (36.446 %).
  const auto m7 = jointLimitMargin(kPi / 4.0, -2.8973, 2.8973, 0.05);
  EXPECT_TRUE(m7.nearer_is_upper);
  EXPECT_NEAR(m7.margin_rad, 2.111902, 1e-6);
  EXPECT_NEAR(m7.margin_fraction * 100.0, 36.446, 1e-3);
}

TEST(ArmBenchMath, NearWithinFivePercentOfTheRangeAndBeyondOutside) {
  // Joint 6, limits [-0.0175, 3.7525], range 3.77: 5 % is 0.1885 rad.
  EXPECT_EQ(jointLimitMargin(-0.0175 + 0.19, -0.0175, 3.7525, 0.05).status, LimitStatus::kOk);
  EXPECT_EQ(jointLimitMargin(-0.0175 + 0.18, -0.0175, 3.7525, 0.05).status, LimitStatus::kNear);
  EXPECT_EQ(jointLimitMargin(3.7525 - 0.001, -0.0175, 3.7525, 0.05).status, LimitStatus::kNear);
  const auto beyond = jointLimitMargin(-0.02, -0.0175, 3.7525, 0.05);
  EXPECT_EQ(beyond.status, LimitStatus::kBeyond);
  EXPECT_NEAR(beyond.margin_rad, -0.0025, 1e-12);
  EXPECT_EQ(jointLimitMargin(3.76, -0.0175, 3.7525, 0.05).status, LimitStatus::kBeyond);
}

// ---- stamps ---------------------------------------------------------------------------------

TEST(ArmBenchMath, StampStatisticsByHand) {
  bench::StampStatistics st(1'000'000);
  // 0, 1, 2, 4, 5 ms: intervals 1, 1, 2, 1 ms. Mean 1.25; deviations -0.25 (x3), 0.75: sum of
  // squares 0.75, / (4 - 1) = 0.25, so the jitter is 0.5 ms. One stamp (3 ms) is missing.
  // Rate: 4 intervals in 5 ms = 800 Hz. A repeated stamp is the same state seen twice.
  for (const int ms : {0, 1, 2, 2, 4, 5}) st.add(TimeNs{ms} * 1'000'000);
  EXPECT_EQ(st.count(), 5u);
  EXPECT_EQ(st.missing(), 1u);
  EXPECT_DOUBLE_EQ(st.intervalMs().mean, 1.25);
  EXPECT_NEAR(st.intervalMs().stddev(), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(st.intervalMs().max, 2.0);
  EXPECT_NEAR(st.rateHz(), 800.0, 1e-9);
  st.add(3'000'000);  // out of order: counted, not used
  EXPECT_EQ(st.outOfOrder(), 1u);
  EXPECT_EQ(st.count(), 5u);
  // Half a period late still rounds to one period: jitter, not a lost stamp.
  bench::StampStatistics late(1'000'000);
  for (const int ns : {0, 1'400'000, 2'000'000}) late.add(TimeNs{ns});
  EXPECT_EQ(late.missing(), 0u);
}

// ---- the swing ------------------------------------------------------------------------------

TEST(ArmBenchMath, QuinticBlendByHand) {
  // u = 1/4: s = 10/64 - 15/256 + 6/1024 = 0.103515625; ds/du = 30 u^2 (1 - u)^2 = 1.0546875.
  const auto b = bench::quinticBlend(0.25);
  EXPECT_DOUBLE_EQ(b.s, 0.103515625);
  EXPECT_DOUBLE_EQ(b.ds_du, 1.0546875);
  EXPECT_DOUBLE_EQ(bench::quinticBlend(0.5).ds_du, 1.875);
  EXPECT_DOUBLE_EQ(bench::quinticBlend(1.0).s, 1.0);
  EXPECT_DOUBLE_EQ(bench::quinticBlend(1.0).ds_du, 0.0);
}

TEST(ArmBenchMath, SwingProfileByHand) {
  const bench::SwingProfile p{0.05, 1.0, 0.5};
  EXPECT_DOUBLE_EQ(p.durationS(), 4.5);
  EXPECT_DOUBLE_EQ(p.peakVelocity(), 0.09375);  // 15/8 * 0.05 / 1
  double q = 0, dq = 0;
  p.sample(0.0, q, dq);
  EXPECT_DOUBLE_EQ(q, 0.0);
  EXPECT_DOUBLE_EQ(dq, 0.0);
  p.sample(0.5, q, dq);  // mid first segment: half way, peak speed
  EXPECT_NEAR(q, 0.025, 1e-15);
  EXPECT_NEAR(dq, 0.09375, 1e-15);
  p.sample(1.0, q, dq);
  EXPECT_NEAR(q, 0.05, 1e-15);
  EXPECT_NEAR(dq, 0.0, 1e-15);
  p.sample(2.0, q, dq);  // mid second segment (+A -> -A over 2 s): through 0 at -peak
  EXPECT_NEAR(q, 0.0, 1e-15);
  EXPECT_NEAR(dq, -0.09375, 1e-15);
  p.sample(3.0, q, dq);
  EXPECT_NEAR(q, -0.05, 1e-15);
  p.sample(4.25, q, dq);  // the hold
  EXPECT_DOUBLE_EQ(q, 0.0);
  EXPECT_DOUBLE_EQ(dq, 0.0);
}

// ---- the routine on a simulated Panda, bench-clocked ----------------------------------------

struct SimBench {
  SimBench() : world(description()), arm(world, "test/arm", sim::SimArmConfig{}) {}
  static sim::WorldDescription description() {
    sim::WorldDescription d;
    sim::AssemblyDescription a;
    a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
    d.assemblies.push_back(a);
    return d;
  }
  int run(const bench::ArmBenchOptions& o, const bench::ArmMoveHook& hook = {}) {
    const bench::ArmTick tick = [this] {
      world.step();
      return world.time();
    };
    return bench::runArmBench(arm, "fci://sim", o, world.time(), tick, hook, out, err);
  }
  sim::World world;
  sim::SimArm arm;
  std::ostringstream out;
  std::ostringstream err;
};

TEST(ArmBench, ReadOnlyOnTheReadyPose) {
  SimBench b;
  bench::ArmBenchOptions o;
  o.duration_s = 0.5;
  const int rc = b.run(o);
  const std::string text = b.out.str();
  ASSERT_EQ(rc, 0) << text << b.err.str();
  // The simulated arm's stamps are its 1 ms physics steps.
  EXPECT_NEAR(benchField(text, "stamp_rate_hz", ""), 1000.0, 1e-6);
  EXPECT_EQ(benchField(text, "stamp_interval_ms", "missing"), 0.0);
  EXPECT_EQ(benchField(text, "states", ""), 501.0);  // t = 0 .. 500 ms inclusive
  // Margins of the ready pose {0, -pi/4, 0, -3pi/4, 0, pi/2, pi/4} to the Panda's limits, by
  // hand (see MarginToTheNearerLimit): J2 0.977402 (lower), J4 0.715606 (lower), J6 1.588296
  // (lower), J7 2.111902 (upper), J1, J3, J5 2.8973. The brakes hold it within 1e-4 rad.
  const std::array<double, 7> margin{2.8973, 0.977402, 2.8973,  0.715606,
                                     2.8973, 1.588296, 2.111902};
  for (int j = 0; j < 7; ++j) {
    const std::string joint = "joint " + std::to_string(j + 1);
    EXPECT_NEAR(benchField(text, joint, "margin_min_rad"), margin[j], 1e-4) << joint;
    EXPECT_NE(benchLine(text, joint).find("status ok"), std::string::npos) << joint;
  }
  EXPECT_NE(text.find("mode_start idle errors none"), std::string::npos);
  EXPECT_NE(text.find("(not sent: read-only)"), std::string::npos);
  EXPECT_NE(text.find("result ok"), std::string::npos);
  EXPECT_EQ(text.find("move_"), std::string::npos);  // read-only: no move
}

TEST(ArmBench, TheSwingTracksAndStaysGentle) {
  SimBench b;
  bench::ArmBenchOptions o;
  o.duration_s = 0.1;
  o.move = true;
  const int rc = b.run(o);
  const std::string text = b.out.str();
  ASSERT_EQ(rc, 0) << text << b.err.str();
  EXPECT_NE(text.find("move_end completed"), std::string::npos);
  // Joint 7 reaches +-0.05 rad. Its tracking error is the inertia's lag, I a / K, plus one
  // cycle's travel: with I of link 7 and the hand below 0.05 kg m^2, a peak 10/sqrt(3) A / T^2 =
  // 0.289 rad/s^2 and K = 50 Nm/rad that is < 3e-4 rad, and 0.094 rad/s x 1 ms ~ 1e-4 rad.
  EXPECT_NEAR(benchField(text, "move_reached_rad", "max"), 0.05, 1e-3);
  EXPECT_NEAR(benchField(text, "move_reached_rad", "min"), -0.05, 1e-3);
  EXPECT_LT(benchField(text, "move_tracking_error_rad", "max_abs"), 1e-3);
  // Its peak speed is the plan's 0.09375 rad/s; the held joints barely move.
  EXPECT_NEAR(benchField(text, "move_peak_velocity_rad_s", "", 6), 0.09375, 0.005);
  for (int j = 0; j < 6; ++j) {
    EXPECT_LT(benchField(text, "move_peak_velocity_rad_s", "", j), 0.01) << "joint " << j + 1;
  }
  // Nothing but joint 7's inertia loads the arm (the device compensates gravity), so every
  // commanded torque stays far below the 10 %-of-tau_max cap (1.2 Nm on joint 7).
  for (int j = 0; j < 7; ++j) {
    EXPECT_LT(benchField(text, "move_peak_torque_Nm", "", j), 0.2) << "joint " << j + 1;
  }
  // Joint 7's margin to its upper limit shrinks by the amplitude: 2.111902 - 0.05.
  EXPECT_NEAR(benchField(text, "joint 7", "margin_min_rad"), 2.061902, 1e-3);
  EXPECT_NE(text.find("mode_end idle"), std::string::npos);
}

TEST(ArmBench, APushDuringTheMoveStopsItOnTheReflex) {
  SimBench b;
  bench::ArmBenchOptions o;
  o.duration_s = 0.1;
  o.move = true;
  const sim::ArmInfo& info = b.world.armInfo(b.world.arm("panda_link0"));
  const sim::BodyId hand = b.world.body(info.scope + info.ee_link);
  // 40 N sideways on the hand, twice the 20 N Cartesian threshold, from 1 s into the move,
  // where joint 7 is at +A and at rest (the end of the first segment): libfranka's estimate,
  // low-passed at 200 Hz (gain 0.56 per 1 ms), passes 20 N within two or three cycles, before
  // the push has sped any joint up to the bench's own 0.15 rad/s guard.
  const bench::ArmMoveHook push = [&](double t) {
    if (t >= 1.0) {
      b.world.applyExternalForce(hand, info.X_WO.linear() * sim::Vector3d(0, 40, 0),
                                 b.world.pose(hand).translation());
    }
  };
  const int rc = b.run(o, push);
  const std::string text = b.out.str();
  EXPECT_EQ(rc, 1) << text;
  const std::string end = benchLine(text, "move_end");
  EXPECT_NE(end.find("move_end reflex mode reflex"), std::string::npos) << end;
  EXPECT_NE(end.find("cartesian_reflex"), std::string::npos) << end;
  EXPECT_LT(benchField(text, "move_cycles", "time_s"), 1.01);  // stopped within 10 ms of it
  EXPECT_NE(text.find("result FAIL"), std::string::npos);
  EXPECT_NE(b.err.str().find("the move ended early: reflex"), std::string::npos) << b.err.str();
}

TEST(ArmBench, NoMoveWhenTheArmStartsNearALimit) {
  SimBench b;
  // Joint 4 at -3.0 rad: 0.0718 rad from its lower limit, 2.4 % of its range.
  sim::Vector7d q = sim::pandaReadyPose();
  q[3] = -3.0;
  b.world.setArmState(b.world.arm("panda_link0"), q);
  bench::ArmBenchOptions o;
  o.duration_s = 0.1;
  o.move = true;
  EXPECT_EQ(b.run(o), 1);
  const std::string text = b.out.str();
  EXPECT_NE(benchLine(text, "joint 4").find("status near"), std::string::npos) << text;
  EXPECT_NEAR(benchField(text, "joint 4", "margin_min_rad"), 0.0718, 1e-4);
  EXPECT_NE(text.find("move_end not_run"), std::string::npos) << text;
  EXPECT_EQ(text.find("move_cycles"), std::string::npos);
}

}  // namespace
}  // namespace hil::test
