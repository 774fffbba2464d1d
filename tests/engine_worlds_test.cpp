// A world per station (issue #17): the bench builds the operator's and the avatar's worlds from
// one world file and steps both every tick. What must hold, against the layout it replaced
// (RunOptions::WorldLayout::kShared, both stations in one world):
//  - the stations never touch, so the split changes no physics: every recorded trajectory of a
//    contact-rich scenario stays within rounding of the one-world run (the two differ only in
//    the order Bullet's broadphase hands the contact pairs to the solver);
//  - it is still deterministic: the same seed twice gives bit-identical signals;
//  - each station's world holds only its station's bodies (the report draws both: WorldView).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "drivers/sim/world.hpp"
#include "hil/engine/engine.hpp"
#include "hil/render/scene.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::engine {
namespace {

using Layout = RunOptions::WorldLayout;

scenario::Scenario load(const std::string& name) {
  scenario::ParseResult r =
      scenario::parseScenarioFile(std::string(HIL_SOURCE_DIR) + "/scenarios/" + name);
  EXPECT_TRUE(r.ok());
  return *r.scenario;
}

/// Every signal value of every cycle, and what the report would draw at the start.
class Trace final : public RunObserver {
 public:
  void onStart(const scenario::Scenario&, const sim::WorldView& worlds,
               const SignalBus& bus) override {
    worlds_at_start = static_cast<int>(worlds.worlds().size());
    scene_at_start = render::captureScene(worlds);
    width = bus.raw().size();
    for (std::size_t i = 0; i < bus.size(); ++i) {
      const SignalId id{static_cast<int>(i)};
      const auto first = static_cast<std::size_t>(bus.values(id).data() - bus.raw().data());
      columns.push_back({bus.info(id).name, first, bus.info(id).size});
      names.push_back(columns.back().name);
    }
  }
  void onCycle(double, const SignalBus& bus) override {
    const std::span<const double> v = bus.raw();
    values.insert(values.end(), v.begin(), v.end());
  }
  void onEvent(const std::string&, double) override {}
  void onFinish(const ScenarioResult&) override {}

  struct Column {
    std::string name;
    std::size_t first{0}, size{0};  ///< in the bus's raw values
  };
  std::vector<Column> columns;
  std::vector<std::string> names;
  std::size_t width{0};        ///< values per cycle
  std::vector<double> values;  ///< cycle after cycle
  int worlds_at_start{0};
  render::Scene scene_at_start;
};

struct LayoutRun {
  ScenarioResult result;
  Trace trace;
};

void run(const scenario::Scenario& s, Layout layout, LayoutRun& out) {
  RunOptions o;
  o.world_layout = layout;
  o.observer = &out.trace;
  out.result = runScenario(s, o);
}

/// The largest |a - b| over every cycle of the components of the signals whose name ends with
/// `suffix` (the first three, positions, for a pose); NaN (not produced yet) must be NaN in both.
double maxDeviation(const Trace& a, const Trace& b, const std::string& suffix,
                    std::size_t components) {
  double worst = 0.0;
  const std::size_t width = a.width;
  for (const Trace::Column& c : a.columns) {
    if (!c.name.ends_with(suffix)) continue;
    for (std::size_t k = 0; k * width < a.values.size(); ++k) {
      for (std::size_t j = 0; j < std::min(components, c.size); ++j) {
        const double va = a.values[k * width + c.first + j];
        const double vb = b.values[k * width + c.first + j];
        if (std::isnan(va) || std::isnan(vb)) {
          EXPECT_EQ(std::isnan(va), std::isnan(vb)) << c.name << " at cycle " << k;
          continue;
        }
        worst = std::max(worst, std::abs(va - vb));
      }
    }
  }
  return worst;
}

void expectAllPassed(const ScenarioResult& r) {
  ASSERT_TRUE(r.completed) << r.error;
  for (const CriterionResult& c : r.criteria) {
    EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;
  }
}

TEST(EngineWorlds, AWorldPerStationMovesNoTrajectoryBeyondRounding) {
  // peg-in-hole: both stations, the SIH carrying the printed part into the hole (the scenario
  // with the most contacts, and the one whose bytes the split changes).
  const scenario::Scenario s = load("ci/peg-in-hole.yaml");
  LayoutRun split, shared;
  run(s, Layout::kPerStation, split);
  run(s, Layout::kShared, shared);
  expectAllPassed(split.result);
  expectAllPassed(shared.result);
  ASSERT_EQ(split.trace.names, shared.trace.names);
  ASSERT_EQ(split.trace.values.size(), shared.trace.values.size());
  EXPECT_EQ(split.trace.worlds_at_start, 2);
  EXPECT_EQ(shared.trace.worlds_at_start, 1);

  ASSERT_EQ(split.trace.width * static_cast<std::size_t>(std::llround(s.duration * 1000.0)),
            split.trace.values.size());
  // The scenario's own tolerance is 5 mm (its object_pose criterion); a split that changed the
  // physics would show at that scale. Rounding-order differences in a contact solver grow
  // (stick or slip decided by a last bit), so the bound is well inside it, not 1e-12.
  std::size_t first_diff = 0;
  while (first_diff < split.trace.values.size() &&
         (split.trace.values[first_diff] == shared.trace.values[first_diff] ||
          (std::isnan(split.trace.values[first_diff]) &&
           std::isnan(shared.trace.values[first_diff])))) {
    ++first_diff;
  }
  std::printf("first difference at t = %.3f s in %s\n",
              static_cast<double>(first_diff / split.trace.width) * 1e-3, [&] {
                for (const auto& c : split.trace.columns) {
                  const std::size_t j = first_diff % split.trace.width;
                  if (j >= c.first && j < c.first + c.size) return c.name.c_str();
                }
                return "";
              }());
  const double palms = maxDeviation(split.trace, shared.trace, "/arm/palm_pose", 3);
  const double joints = maxDeviation(split.trace, shared.trace, "/arm/q", 7);
  EXPECT_LT(palms, 2e-3);
  EXPECT_LT(joints, 0.01);
  std::printf(
      "peg-in-hole, a world per station vs one world: palm positions <= %.3g m, "
      "joints <= %.3g rad\n",
      palms, joints);
}

TEST(EngineWorlds, SameSeedGivesBitIdenticalSignalsWithAWorldPerStation) {
  scenario::Scenario s = load("ci/table-contact-feedback.yaml");
  s.duration = 3.0;
  LayoutRun a, b;
  run(s, Layout::kPerStation, a);
  run(s, Layout::kPerStation, b);
  ASSERT_TRUE(a.result.completed) << a.result.error;
  ASSERT_EQ(a.trace.values.size(), b.trace.values.size());
  ASSERT_FALSE(a.trace.values.empty());
  EXPECT_EQ(std::memcmp(a.trace.values.data(), b.trace.values.data(),
                        a.trace.values.size() * sizeof(double)),
            0);
}

TEST(EngineWorlds, TheReportDrawsBothStationsFromTheirTwoWorlds) {
  // What the report renders at the start: the same solids as one world holding both stations
  // (the table, the objects, four arms, the hands' pads), now composed from two worlds.
  scenario::Scenario s = load("ci/table-contact-feedback.yaml");
  s.duration = 0.01;
  LayoutRun split, shared;
  run(s, Layout::kPerStation, split);
  run(s, Layout::kShared, shared);
  const render::Scene& one = shared.trace.scene_at_start;
  const render::Scene& two = split.trace.scene_at_start;
  // fixtures/worlds/bimanual.yaml's four objects and both stations' arms, plus the hands'
  // finger pads (SimHand adds them to its arm's world).
  ASSERT_EQ(two.primitives.size(), one.primitives.size());
  std::vector<bool> used(two.primitives.size(), false);
  int operator_parts = 0, avatar_parts = 0;
  for (const render::Primitive& p : one.primitives) {
    bool found = false;
    for (std::size_t i = 0; i < two.primitives.size() && !found; ++i) {
      const render::Primitive& q = two.primitives[i];
      if (used[i] || q.kind != p.kind || !(q.colour == p.colour)) continue;
      // At t = 0 nothing has moved: the same poses, composed the same way.
      if ((q.X_WP.matrix() - p.X_WP.matrix()).cwiseAbs().maxCoeff() > 1e-12) continue;
      used[i] = found = true;
    }
    EXPECT_TRUE(found) << "a primitive at " << p.X_WP.translation().transpose();
    if (p.colour == render::palette::kOperatorArm) ++operator_parts;
    if (p.colour == render::palette::kAvatarArm) ++avatar_parts;
  }
  EXPECT_GT(operator_parts, 2 * 7);  // every moving link of both operator arms
  EXPECT_GT(avatar_parts, 2 * 7);
}

}  // namespace
}  // namespace hil::engine
