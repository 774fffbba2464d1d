// One ArmModel shared by threads that each own their ArmData: every thread gets, bit for bit,
// what one thread alone gets. The only thing the threads share is the const model; each writes
// to its own data and its own result slots, sized before the threads start, so the test is
// also meant for ThreadSanitizer (a write through the shared model would be a reported race).
#include <array>
#include <cmath>
#include <cstddef>
#include <latch>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "controllers/arm_model.hpp"
#include "controllers/avatar_arm_controller.hpp"
#include "tests/support/arm_models.hpp"

namespace hil::controllers {
namespace {

constexpr int kThreads = 4;
constexpr int kConfigs = 200;

// Everything the model computes at one (q, dq, ddq).
struct Terms {
  Isometry3d X_OH;
  Isometry3d X_OS;
  Jacobian O_J_H;
  Jacobian S_J_S;
  Matrix7d M;
  Vector7d c;
  Vector7d tau_g;
  Vector7d tau_id;
  Vector7d ik_step;
};

bool operator==(const Terms& a, const Terms& b) {
  return a.X_OH.matrix() == b.X_OH.matrix() && a.X_OS.matrix() == b.X_OS.matrix() &&
         a.O_J_H == b.O_J_H && a.S_J_S == b.S_J_S && a.M == b.M && a.c == b.c &&
         a.tau_g == b.tau_g && a.tau_id == b.tau_id && a.ik_step == b.ik_step;
}

Vector7d configuration(int i) {
  Vector7d q;
  for (int j = 0; j < kArmDof; ++j) q(j) = 0.3 * std::sin(0.37 * i + j) + (j == 3 ? -1.8 : 0.0);
  return q;
}

// The terms at configuration after configuration. Repeating each q once exercises the data's
// per-q caches (a second call at one q takes the cached pass).
void evaluate(const ArmModel& model, ArmData& data, std::vector<Terms>& out) {
  const FrameId hand = model.tipFrame();
  const FrameId sensor = model.frame("ft_sensor_frame");
  const Isometry3d X_OH_d = model.pose(data, configuration(-1), hand);
  for (int i = 0; i < kConfigs; ++i) {
    const Vector7d q = configuration(i);
    const Vector7d dq = 0.5 * configuration(i + 7);
    const Vector7d ddq = configuration(i + 13);
    Terms& t = out[static_cast<std::size_t>(i)];
    t.X_OH = model.pose(data, q, hand);
    t.X_OS = model.pose(data, q, sensor);
    model.zeroJacobian(data, q, hand, t.O_J_H);
    model.bodyJacobian(data, q, sensor, t.S_J_S);
    model.mass(data, q, t.M);
    model.coriolis(data, q, dq, t.c);
    model.gravity(data, q, t.tau_g);
    model.inverseDynamics(data, q, dq, ddq, t.tau_id);
    t.ik_step = model.ikStep(data, q, X_OH_d, hand, 0.05);
  }
}

TEST(ArmModelThreads, SharedModelOwnDataMatchesOneThread) {
  const std::shared_ptr<const ArmModel> model = test::pandaFtHandModel();
  ArmData alone = model->makeData();
  std::vector<Terms> expected(kConfigs);
  evaluate(*model, alone, expected);

  // Data and results per thread, made before any thread starts.
  std::vector<ArmData> data;
  std::vector<std::vector<Terms>> results(kThreads, std::vector<Terms>(kConfigs));
  for (int k = 0; k < kThreads; ++k) data.push_back(model->makeData());
  std::latch start(kThreads);  // all threads evaluate at once
  std::vector<std::thread> threads;
  for (int k = 0; k < kThreads; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    threads.emplace_back([&, ku] {
      start.arrive_and_wait();
      evaluate(*model, data[ku], results[ku]);
    });
  }
  for (std::thread& t : threads) t.join();

  for (int k = 0; k < kThreads; ++k) {
    for (int i = 0; i < kConfigs; ++i) {
      EXPECT_TRUE(results[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)] ==
                  expected[static_cast<std::size_t>(i)])
          << "thread " << k << ", configuration " << i;
    }
  }
}

// The controllers' path: controllers on one shared model, each on its own thread, command what
// one controller alone commands.
std::vector<ArmCommand> avatarCommands(std::shared_ptr<const ArmModel> model) {
  AvatarArmController controller(std::move(model), "hand_frame");
  AvatarArmCommandInput in;
  in.received = true;
  in.age = 0.002;
  in.X_OH_goal.translation() << 0.45, 0.05, 0.35;
  std::vector<ArmCommand> commands;
  commands.reserve(kConfigs);
  for (int i = 0; i < kConfigs; ++i) {
    ArmState state;
    for (int j = 0; j < kArmDof; ++j) {
      state.q[static_cast<std::size_t>(j)] = configuration(i)(j);
      state.dq[static_cast<std::size_t>(j)] = 0.1 * configuration(i + 7)(j);
    }
    state.robot_mode = RobotMode::kMove;
    state.time = static_cast<TimeNs>(i) * 1'000'000;
    commands.push_back(controller.step(state, in).command);
  }
  return commands;
}

TEST(ArmModelThreads, ControllersOnOneSharedModelMatchOneAlone) {
  const std::shared_ptr<const ArmModel> model = test::pandaFtHandModel();
  const std::vector<ArmCommand> expected = avatarCommands(model);
  std::array<std::vector<ArmCommand>, kThreads> results;
  std::latch start(kThreads);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < kThreads; ++k) {
    threads.emplace_back([&, k] {
      start.arrive_and_wait();
      results[k] = avatarCommands(model);  // each thread's copy of the pointer, own controller
    });
  }
  for (std::thread& t : threads) t.join();
  for (std::size_t k = 0; k < kThreads; ++k) {
    ASSERT_EQ(results[k].size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(results[k][i].tau_J, expected[i].tau_J) << "thread " << k << ", step " << i;
    }
  }
}

}  // namespace
}  // namespace hil::controllers
