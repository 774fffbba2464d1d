// What the two simulated hands (SVH right, SIH left) and two gloves add to the 1 ms world step:
// the bimanual world (fixtures/worlds/bimanual.yaml: 4 braked Pandas, table, objects) stepped
// bare, and stepped with both hands and gloves reading, writing and sensing, the fingers
// opening and closing (a 2 s cycle) through the glove mapping. Issue #6's budget: <= 25 us.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>

#include "controllers/hand_mapping.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"

namespace {

using namespace hil;

sim::World makeWorld() {
  return sim::World(
      sim::loadWorldFile(std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml"));
}

void BM_WorldStepBare(benchmark::State& state) {
  sim::World world = makeWorld();
  for (int k = 0; k < 500; ++k) world.step();
  for (auto _ : state) world.step();
}
BENCHMARK(BM_WorldStepBare)->Unit(benchmark::kMicrosecond);

void BM_WorldStepWithHandsAndGloves(benchmark::State& state) {
  sim::World world = makeWorld();
  sim::SimHandConfig rc;
  rc.arm_base_link = "avatar/right_panda_link0";
  sim::SimHandConfig lc;
  lc.kind = sim::SimHandConfig::Kind::kSih;
  lc.arm_base_link = "avatar/left_panda_link0";
  sim::SimHand right(world, "right", rc), left(world, "left", lc);
  sim::SimGlove glove_r(world, "glove_r", {}), glove_l(world, "glove_l", {});
  for (drivers::Device* d :
       std::initializer_list<drivers::Device*>{&right, &left, &glove_r, &glove_l}) {
    d->configure();
    d->activate();
  }
  const controllers::HandMapping svh(controllers::svhHandMapping());
  const controllers::HandMapping sih(controllers::sihHandMapping());
  controllers::GloveState gs;
  controllers::HandState hs;
  int k = 0;
  auto cycle = [&] {
    const double s = 0.5 - 0.5 * std::cos(2.0 * 3.14159265358979 * (k++ % 2000) / 2000.0);
    glove_r.setHumanFlexion({s, s, s, s, s});
    glove_l.setHumanFlexion({s, s, s, s, s});
    (void)glove_r.read(world.time(), gs);
    (void)right.write(world.time(), svh.map(gs));
    (void)glove_l.read(world.time(), gs);
    (void)left.write(world.time(), sih.map(gs));
    (void)right.read(world.time(), hs);
    (void)left.read(world.time(), hs);
    world.step();
  };
  for (int i = 0; i < 500; ++i) cycle();
  for (auto _ : state) cycle();
}
BENCHMARK(BM_WorldStepWithHandsAndGloves)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
