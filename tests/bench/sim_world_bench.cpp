// One 1 ms cycle of the bimanual world (avatar + operator station: 4 Pandas with F/T sensors
// and hand stand-ins, a table, a few objects), with every SimArm and SimFtSensor reading and
// writing as the runtime would; and, in the same run, the bare btMultiBodyDynamicsWorld::
// stepSimulation of the same world without devices, so the devices' share shows as a ratio.
// Target: median cycle < 60 us. Run: sim_world_bench --benchmark_repetitions=9
#include <benchmark/benchmark.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include "tests/support/bimanual_sim_rig.hpp"

namespace {

using namespace hil::sim;

// The shared rig, warmed up: contacts and caches settle first.
struct Station : hil::test::BimanualSimRig {
  Station() {
    for (int i = 0; i < 1000; ++i) cycle();
  }
};

void BM_BimanualCycleWithDevices(benchmark::State& st) {
  Station station;
  for (auto _ : st) {
    station.cycle();
    benchmark::DoNotOptimize(station.state);
  }
}
BENCHMARK(BM_BimanualCycleWithDevices)->Unit(benchmark::kMicrosecond);

void BM_BimanualBareStepSimulation(benchmark::State& st) {
  // The same world in the same state: the devices run the warm-up, then are shut down (which
  // unhooks them; their brakes are released again as in a motion) and gravity is switched off,
  // so that nothing moves without the devices holding it: the solver sees the same rows (no
  // brake rows, the same hard stops active) and the same contact pairs. Only the devices' work
  // is missing.
  Station station;
  for (auto& a : station.arms) a->shutdown();
  for (auto& s : station.sensors) s->shutdown();
  for (int k = 0; k < station.world.armCount(); ++k) {
    station.world.setArmBrakes(ArmId{k}, Vector7d::Zero());  // as the devices had them
  }
  btMultiBodyDynamicsWorld& bullet = station.world.bulletWorld();
  bullet.setGravity(btVector3(0, 0, 0));
  for (auto _ : st) {
    bullet.stepSimulation(kStepS, 0, kStepS);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_BimanualBareStepSimulation)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
