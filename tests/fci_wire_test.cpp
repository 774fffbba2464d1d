// The FCI driver (drivers/fci) over the wire-backed libfranka stand-in
// (tests/support/franka_shim/wire_robot.hpp) against the bench's FCI protocol-5 server
// (hil/devices/fci_server.hpp) on a loopback address, TCP 1337 and the UDP stream, the world
// stepped at 1 kHz on the wall clock by a thread of its own, as `hil emulate fci://` does.
// Nothing in-process joins the driver to the simulated arm: every state and command crosses the
// wire, so what is checked here is the driver + stand-in + server chain as a libfranka program
// would see it:
//  - configure() connects (Connect, version 5) and loads the served model library (dlopen);
//    with nothing listening at the address it fails naming the address;
//  - a zero-torque motion holds the arm (the robot adds gravity): it stays where it was;
//  - the robot's model through the driver (franka::Model on the dlopen()ed library) at a moving
//    state: J dq against central differences of the streamed O_T_EE (the simulated arm's own
//    Bullet kinematics), and c against the served arm's ArmModel (KDL) at 1e-9;
//  - a 5 Nm torque step from the hold (above FCI's 1000 Nm/s) is a reflex with
//    controller_torque_discontinuity, the driver's automatic error recovery returns the arm to
//    Idle, and the next motion runs; the server counts two motions.
// Real time: ~3 s of wall clock. Not built where the real libfranka is (tests/CMakeLists.txt).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "controllers/pose_math.hpp"
#include "drivers/fci/franka_api.hpp"
#include "drivers/monotonic_clock.hpp"
#include "tests/support/served_panda.hpp"

namespace hil::test {
namespace {

using controllers::ArmCommand;
using controllers::ArmError;
using controllers::ArmState;
using controllers::RobotMode;
using Eigen::Vector3d;

/// The served Panda, stepped at 1 kHz against absolute deadlines (as hil emulate paces it).
class ServedPandaAt1kHz {
 public:
  explicit ServedPandaAt1kHz(std::uint32_t address)
      : rig_(address), thread_([this] {
          std::int64_t deadline = drivers::monotonicNs();
          while (!stop_.load()) {
            rig_.server.beforeStep(rig_.world.time());
            rig_.world.step();
            rig_.server.afterStep(rig_.world.time());
            deadline += 1'000'000;
            drivers::sleepUntilNs(deadline);
          }
        }) {}
  ~ServedPandaAt1kHz() {
    stop_.store(true);
    thread_.join();
  }
  ServedPandaAt1kHz(const ServedPandaAt1kHz&) = delete;
  ServedPandaAt1kHz& operator=(const ServedPandaAt1kHz&) = delete;

  [[nodiscard]] devices::FciServerStats stats() const { return rig_.server.stats(); }
  /// The served arm's model (built at configure(), never written after).
  [[nodiscard]] const controllers::ArmModel& model() const { return *rig_.arm.model(); }

 private:
  ServedPandaRig rig_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// What the driver's loop saw, cycle by cycle (written on the loop thread, read after it ends).
struct Seen {
  std::int64_t cycle{0};
  ArmState state;
};

/// A scripted controller inside the driver's cycle: `step` decides the command of each cycle.
class ScriptSink final : public drivers::CycleSink {
 public:
  ScriptSink(drivers::fci::FciArm& arm) : arm_(arm) {}
  void onCycle(controllers::TimeNs now, controllers::TimeNs /*dt*/) noexcept override {
    ArmState s;
    (void)arm_.read(now, s);
    seen.push_back({cycle, s});
    if (script) script(*this, s, now);
    ++cycle;
    if (cycle >= stop_at) arm_.stopSelfClocked();
  }
  void write(controllers::TimeNs now, const std::array<double, 7>& tau) noexcept {
    ArmCommand c;
    c.tau_J = tau;
    (void)arm_.write(now, c);
  }

  drivers::fci::FciArm& arm_;
  std::function<void(ScriptSink&, const ArmState&, controllers::TimeNs)> script;
  std::vector<Seen> seen;
  std::int64_t cycle{0};
  std::int64_t stop_at{0};
};

TEST(FciWire, WithNothingListeningConfigureNamesTheAddress) {
  drivers::fci::FciArm arm("fci/panda", {"fci://127.0.21.9", {}});
  try {
    arm.configure();
    FAIL() << "configure() should fail: nothing listens at 127.0.21.9:1337";
  } catch (const drivers::ConfigurationError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.21.9"), std::string::npos) << e.what();
  }
}

TEST(FciWire, TheDriverHoldsMovesRecoversAndModelsThroughTheServer) {
  ServedPandaAt1kHz panda(0x7F001502);  // 127.0.21.2
  drivers::fci::FciArm arm("fci/panda", {"fci://127.0.21.2?realtime=ignore", {}});
  ASSERT_NO_THROW(arm.configure());
  arm.activate();
  ScriptSink sink(arm);
  sink.seen.reserve(6000);

  // The script, by cycle: 0-49 reading; 50-549 zero torque (a motion, held by the robot's
  // gravity compensation); 550 a 5 Nm step on joint 1 (a reflex); then recovery is asked for
  // until the arm is Idle, and from 10 cycles later (`moving`) 1 Nm on joints 1 and 4 beyond
  // gravity, ramped at 100 Nm/s, starts the next motion (the arm swings; the model is asked
  // 150 cycles into it).
  struct ModelAt {
    std::int64_t cycle{0};
    bool ok{false};
    controllers::Vector7d c;
    controllers::Jacobian J;
  };
  std::vector<ModelAt> models;
  models.reserve(50);
  std::int64_t reflex_seen = -1, idle_again = -1;
  sink.stop_at = 5000;  // until the script sets it
  sink.script = [&](ScriptSink& k, const ArmState& s, controllers::TimeNs now) {
    const std::int64_t i = k.cycle;
    std::array<double, 7> tau{};
    if (i >= 50 && i < 550) {
      k.write(now, tau);
    } else if (i == 550) {
      tau[0] = 5.0;
      k.write(now, tau);
    } else if (i > 550) {
      if (s.robot_mode == RobotMode::kReflex) {
        if (reflex_seen < 0) reflex_seen = i;
        (void)arm.requestAutomaticErrorRecovery();
      } else if (reflex_seen >= 0 && s.robot_mode == RobotMode::kIdle && idle_again < 0) {
        idle_again = i;
      }
      const std::int64_t moving = idle_again >= 0 ? i - (idle_again + 10) : -1;
      if (moving >= 0) {
        tau[0] = tau[3] = 0.1 * static_cast<double>(std::min<std::int64_t>(moving + 1, 10));
        k.write(now, tau);
      }
      if (moving > 200) {
        // Ramped down at 100 Nm/s (what the stations' rate limit does).
        for (const std::size_t j : {0U, 3U}) {
          tau[j] = std::max(0.0, 1.0 - 0.1 * static_cast<double>(moving - 200));
        }
        k.write(now, tau);
      }
      if (moving >= 150 && moving < 200) {
        ModelAt m;
        m.cycle = i;
        m.ok = arm.robotModel(m.c, m.J);
        models.push_back(m);
      }
      if (moving == 200) k.stop_at = i + 150;
    }
  };
  std::thread loop([&] { arm.runSelfClocked(sink); });
  loop.join();
  arm.shutdown();
  ASSERT_LT(sink.seen.size(), 5000U) << arm.lastException();

  // Consecutive device time stamps: one state per 1 ms (message_id), none delivered twice.
  for (std::size_t k = 1; k < 550; ++k) {
    ASSERT_GT(sink.seen[k].state.time, sink.seen[k - 1].state.time) << k;
  }
  // The hold: in Move from shortly after the first write, and still where it started.
  const ArmState& before = sink.seen[40].state;
  const ArmState& held = sink.seen[540].state;
  EXPECT_EQ(before.robot_mode, RobotMode::kIdle);
  EXPECT_EQ(held.robot_mode, RobotMode::kMove);
  for (std::size_t j = 0; j < 7; ++j) EXPECT_NEAR(held.q[j], before.q[j], 2e-3) << j;

  auto at = [&](std::int64_t i) -> const ArmState& {
    return sink.seen[static_cast<std::size_t>(i)].state;
  };
  // The step: a reflex with the torque-discontinuity flag, recovered, and the next motion.
  ASSERT_GT(reflex_seen, 550);
  EXPECT_LT(reflex_seen, 600);
  EXPECT_EQ(at(reflex_seen).robot_mode, RobotMode::kReflex);
  EXPECT_TRUE(at(reflex_seen).last_motion_errors.test(ArmError::controller_torque_discontinuity))
      << arm.lastException();
  ASSERT_GT(idle_again, reflex_seen) << "recovery should return the arm to Idle";
  EXPECT_EQ(sink.seen.back().state.robot_mode, RobotMode::kMove);

  // The model in the second motion, at the first of its states whose neighbours are 1 ms before
  // and after it (a state the wall clock skipped is not one): J dq against central differences
  // of O_T_EE.
  ASSERT_EQ(models.size(), 50U);
  const ModelAt* m = nullptr;
  for (const ModelAt& candidate : models) {
    const std::int64_t k = candidate.cycle;
    if (at(k + 1).time - at(k).time == 1'000'000 && at(k).time - at(k - 1).time == 1'000'000) {
      m = &candidate;
      break;
    }
  }
  ASSERT_NE(m, nullptr) << "no three consecutive states in 50";
  ASSERT_TRUE(m->ok);
  const std::int64_t kModelAt = m->cycle;
  const controllers::Jacobian& J_at = m->J;
  auto p = [](const ArmState& s) { return Vector3d(s.O_T_EE[12], s.O_T_EE[13], s.O_T_EE[14]); };
  const double dt = 2e-3;
  const Vector3d v_fd = (p(at(kModelAt + 1)) - p(at(kModelAt - 1))) / dt;
  const Vector3d v_model = J_at.topRows<3>() * controllers::toVector(at(kModelAt).dq);
  ASSERT_GT(v_fd.norm(), 0.01) << "the arm should be moving";
  EXPECT_LT((v_model - v_fd).norm(), 0.02 * v_fd.norm())
      << "J dq " << v_model.transpose() << " vs differences " << v_fd.transpose();
  // c against the served arm's own model (KDL on the URDF, the hand folded in).
  const controllers::ArmModel& served = panda.model();
  controllers::ArmData d = served.makeData();
  controllers::Vector7d c_ref;
  served.coriolis(d, controllers::toVector(at(kModelAt).q), controllers::toVector(at(kModelAt).dq),
                  c_ref);
  EXPECT_GT(c_ref.norm(), 1e-6);
  for (std::size_t j = 0; j < 7; ++j) {
    EXPECT_NEAR(m->c[static_cast<int>(j)], c_ref[static_cast<int>(j)], 1e-9) << j;
  }

  const devices::FciServerStats st = panda.stats();
  EXPECT_EQ(st.motions, 2U);
  EXPECT_EQ(st.connections, 1U);
  EXPECT_EQ(st.bad_datagrams, 0U);
  EXPECT_EQ(st.model_libraries_sent, 1U);
  EXPECT_EQ(arm.diagnostics().aborted_motions, 1U);
  EXPECT_EQ(arm.diagnostics().recoveries, 1U);
}

}  // namespace
}  // namespace hil::test
