// Cost of ArmModel's real-time calls for one arm (panda_ft_hand.urdf, chain to the hand frame:
// 12 segments, 7 moving). Budget: one arm's model terms and one IK step each well under 10 us,
// since a 1 kHz step runs two arms plus the controllers on one core.
//
// Every iteration takes the next of 64 configurations: the data keeps the last q's kinematics,
// so a benchmark that repeats one q would time the cache instead of the arithmetic a loop pays
// for.
#include <array>
#include <cstddef>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "controllers/arm_model.hpp"

namespace hil::controllers {
namespace {

constexpr std::size_t kConfigs = 64;

struct Bench {
  Bench()
      : model(ArmModel::fromFile(std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf",
                                 "panda_link0", "hand_frame")),
        data(model.makeData()),
        tip(model.tipFrame()) {
    std::mt19937 rng(1234);
    const JointLimits& limits = model.limits();
    for (std::size_t i = 0; i < kConfigs; ++i) {
      for (int j = 0; j < kArmDof; ++j) {
        q[i](j) = std::uniform_real_distribution<double>(limits.q_min(j), limits.q_max(j))(rng);
        dq[i](j) = std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
      }
    }
    // IK targets: the pose at a configuration 0.05 rad away from the one the step starts at,
    // the size of error a 1 kHz tracking loop sees.
    for (std::size_t i = 0; i < kConfigs; ++i) {
      X_d[i] = model.pose(data, q[i] + Vector7d::Constant(0.05), tip);
    }
  }
  const ArmModel model;
  ArmData data;  // one user's workspace, as a controller holds it
  FrameId tip;
  std::array<Vector7d, kConfigs> q{};
  std::array<Vector7d, kConfigs> dq{};
  std::array<Isometry3d, kConfigs> X_d{};
};

Bench& bench() {
  static Bench b;
  return b;
}

// Times `call(b, k)`, k the next configuration each iteration; `call` hands its outputs to
// DoNotOptimize.
template <typename Call>
void timeCalls(benchmark::State& state, Call&& call) {
  Bench& b = bench();
  std::size_t i = 0;
  for (auto _ : state) {
    call(b, i++ % kConfigs);
    benchmark::ClobberMemory();
  }
}

// One model term into `out` per iteration.
template <typename Out, typename Call>
void timeTerm(benchmark::State& state, Call&& call) {
  Out out;
  timeCalls(state, [&](Bench& b, std::size_t k) {
    call(b, k, out);
    benchmark::DoNotOptimize(out);
  });
}

// FK + zero Jacobian + Coriolis + mass: the model terms of one arm's control step; with
// gravity, all of libfranka's model terms.
void armCycle(benchmark::State& state, bool with_gravity) {
  Jacobian O_J_F;
  Matrix7d M;
  Vector7d c;
  Vector7d tau_g = Vector7d::Zero();
  timeCalls(state, [&](Bench& b, std::size_t k) {
    Isometry3d X_OF = b.model.pose(b.data, b.q[k], b.tip);
    b.model.zeroJacobian(b.data, b.q[k], b.tip, O_J_F);
    b.model.coriolis(b.data, b.q[k], b.dq[k], c);
    b.model.mass(b.data, b.q[k], M);
    if (with_gravity) b.model.gravity(b.data, b.q[k], tau_g);
    benchmark::DoNotOptimize(X_OF);
    benchmark::DoNotOptimize(O_J_F);
    benchmark::DoNotOptimize(c);
    benchmark::DoNotOptimize(M);
    benchmark::DoNotOptimize(tau_g);
  });
}
void BM_ArmCycle(benchmark::State& state) { armCycle(state, false); }
BENCHMARK(BM_ArmCycle);
void BM_ArmCycleWithGravity(benchmark::State& state) { armCycle(state, true); }
BENCHMARK(BM_ArmCycleWithGravity);

void BM_IkStep(benchmark::State& state) {
  timeTerm<Vector7d>(state, [](Bench& b, std::size_t k, Vector7d& step) {
    step = b.model.ikStep(b.data, b.q[k], b.X_d[k], b.tip, 0.01);
  });
}
BENCHMARK(BM_IkStep);

void BM_Pose(benchmark::State& state) {
  timeTerm<Isometry3d>(state, [](Bench& b, std::size_t k, Isometry3d& X_OF) {
    X_OF = b.model.pose(b.data, b.q[k], b.tip);
  });
}
BENCHMARK(BM_Pose);

void BM_ZeroJacobian(benchmark::State& state) {
  timeTerm<Jacobian>(state, [](Bench& b, std::size_t k, Jacobian& O_J_F) {
    b.model.zeroJacobian(b.data, b.q[k], b.tip, O_J_F);
  });
}
BENCHMARK(BM_ZeroJacobian);

void BM_BodyJacobian(benchmark::State& state) {
  timeTerm<Jacobian>(state, [](Bench& b, std::size_t k, Jacobian& F_J_F) {
    b.model.bodyJacobian(b.data, b.q[k], b.tip, F_J_F);
  });
}
BENCHMARK(BM_BodyJacobian);

void BM_Mass(benchmark::State& state) {
  timeTerm<Matrix7d>(state,
                     [](Bench& b, std::size_t k, Matrix7d& M) { b.model.mass(b.data, b.q[k], M); });
}
BENCHMARK(BM_Mass);

void BM_Coriolis(benchmark::State& state) {
  timeTerm<Vector7d>(state, [](Bench& b, std::size_t k, Vector7d& c) {
    b.model.coriolis(b.data, b.q[k], b.dq[k], c);
  });
}
BENCHMARK(BM_Coriolis);

void BM_Gravity(benchmark::State& state) {
  timeTerm<Vector7d>(state, [](Bench& b, std::size_t k, Vector7d& tau_g) {
    b.model.gravity(b.data, b.q[k], tau_g);
  });
}
BENCHMARK(BM_Gravity);

}  // namespace
}  // namespace hil::controllers

BENCHMARK_MAIN();
