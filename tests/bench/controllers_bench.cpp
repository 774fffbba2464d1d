// Controller step times: the avatar and operator arm controllers (issue target: under 20 us
// median and 50 us p99 per step). Each benchmark iteration is one step; the p99 is measured
// over per-step clock readings and reported as a counter next to Google Benchmark's times.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "controllers/avatar_arm_controller.hpp"
#include "controllers/hand_mapping.hpp"
#include "controllers/operator_arm_controller.hpp"
#include "controllers/pose_math.hpp"
#include "tests/support/arm_models.hpp"

namespace {

using namespace hil::controllers;

// One model, shared by every controller below (each makes its own data).
std::shared_ptr<const ArmModel> model() { return hil::test::pandaFtHandModel(); }

ArmState movingState(int k) {
  ArmState s;
  const double t = k * 1e-3;
  s.q = {0.1 + 0.2 * std::sin(t), -0.5, 0.05, -2.1 + 0.1 * std::cos(t), 0.02, 1.7, 0.8};
  s.dq = {0.2 * std::cos(t), 0, 0, -0.1 * std::sin(t), 0, 0, 0};
  s.robot_mode = RobotMode::kMove;
  s.time = static_cast<TimeNs>(k) * 1'000'000;
  return s;
}

template <typename Step>
void timeSteps(benchmark::State& state, Step&& step) {
  std::vector<double> us;
  us.reserve(1 << 20);
  int k = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    step(k++);
    const auto t1 = std::chrono::steady_clock::now();
    if (us.size() < us.capacity())
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
  }
  std::sort(us.begin(), us.end());
  if (!us.empty()) {
    state.counters["p50_us"] = us[us.size() / 2];
    state.counters["p99_us"] =
        us[static_cast<std::size_t>(0.99 * static_cast<double>(us.size() - 1))];
  }
}

void BM_AvatarArmStep(benchmark::State& state) {
  AvatarArmController c(model(), "hand_frame");
  AvatarArmCommandInput in;
  in.received = true;
  in.age = 0.002;
  in.X_OH_goal.translation() << 0.45, 0.05, 0.35;
  timeSteps(state, [&](int k) { benchmark::DoNotOptimize(c.step(movingState(k), in).command); });
}
BENCHMARK(BM_AvatarArmStep);

void BM_OperatorArmStep(benchmark::State& state) {
  OperatorArmConfig cfg;
  cfg.predictive_model = true;
  OperatorArmController c(model(), "ft_sensor_frame", "hand_frame", model(), "hand_frame", cfg);
  OperatorArmInput in;
  in.ft_valid = true;
  in.ft.S_F = {1.0, -2.0, 5.0, 0.1, 0.0, -0.05};
  in.avatar_wrench_valid = true;
  in.H_F_avatar << 0, 0, -3, 0, 0.1, 0;
  in.q_avatar_valid = true;
  timeSteps(state, [&](int k) {
    in.arm = movingState(k);
    in.q_avatar = toVector(in.arm.q);
    in.q_avatar[0] = 2.85;  // near the limit: the tau_la branch with its pseudo-inverse runs
    benchmark::DoNotOptimize(c.step(in).command);
  });
}
BENCHMARK(BM_OperatorArmStep);

void BM_HandMappingAndBrakes(benchmark::State& state) {
  const HandMapping svh(svhHandMapping());
  HapticBrakes brakes(svhHandMapping().brakes);
  GloveState glove;
  HandState hand;
  hand.channel_count = 9;
  timeSteps(state, [&](int k) {
    glove.angle[5] = 1e-3 * (k % 1000);
    hand.current[3] = 4e-4 * (k % 1000);
    benchmark::DoNotOptimize(svh.map(glove));
    benchmark::DoNotOptimize(brakes.update(svh.feedback(hand)));
  });
}
BENCHMARK(BM_HandMappingAndBrakes);

}  // namespace

BENCHMARK_MAIN();
