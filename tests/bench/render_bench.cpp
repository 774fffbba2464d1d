// Rendering the bimanual world offscreen (OSMesa): one 640x480 frame from the avatar's head
// camera and from the overview camera (target: < 50 ms a frame on this machine), the PNG
// encoding a key frame adds, and capturing the scene from the world (what the report does every
// 100 ms of simulated time). Run: render_bench --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <string>

#include "drivers/sim/world.hpp"
#include "hil/render/camera.hpp"
#include "hil/render/png.hpp"
#include "hil/render/renderer.hpp"
#include "hil/render/scene.hpp"

namespace {

const std::string kWorld = std::string(HIL_SOURCE_DIR) + "/fixtures/worlds/bimanual.yaml";

void renderFrame(benchmark::State& st, const hil::render::Camera& camera) {
  const hil::sim::World world(hil::sim::loadWorldFile(kWorld));
  const hil::render::Scene scene = hil::render::captureScene(world);
  hil::render::Renderer renderer(640, 480);
  hil::render::Image image;
  for (auto _ : st) {
    renderer.render(scene, camera, {}, image);
    benchmark::DoNotOptimize(image.rgb.data());
  }
  st.counters["primitives"] = static_cast<double>(scene.primitives.size());
  st.SetLabel(renderer.rendererName());
}

void BM_RenderHeadCamera640x480(benchmark::State& st) {
  renderFrame(st, hil::render::headCamera());
}
BENCHMARK(BM_RenderHeadCamera640x480)->Unit(benchmark::kMillisecond);

void BM_RenderOverview640x480(benchmark::State& st) {
  renderFrame(st, hil::render::overviewCamera());
}
BENCHMARK(BM_RenderOverview640x480)->Unit(benchmark::kMillisecond);

void BM_EncodePng640x480(benchmark::State& st) {
  const hil::sim::World world(hil::sim::loadWorldFile(kWorld));
  hil::render::Renderer renderer(640, 480);
  const hil::render::Image image =
      renderer.render(hil::render::captureScene(world), hil::render::headCamera());
  std::size_t bytes = 0;
  for (auto _ : st) {
    const std::string png = hil::render::encodePng(image);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  st.counters["png_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodePng640x480)->Unit(benchmark::kMillisecond);

void BM_CaptureScene(benchmark::State& st) {
  const hil::sim::World world(hil::sim::loadWorldFile(kWorld));
  for (auto _ : st) {
    hil::render::Scene scene = hil::render::captureScene(world);
    benchmark::DoNotOptimize(scene.primitives.data());
  }
}
BENCHMARK(BM_CaptureScene)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
