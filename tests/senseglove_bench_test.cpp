// The glove bench routine (hil/bench/glove_bench.hpp, what `hil bench senseglove://` runs) over
// the SenseGlove driver compiled against the SGCore stand-in, whose glove is a SimGlove in a
// world a thread steps at 1 kHz on the wall clock while a modelled wearer moves the fingers.
// Expected figures from the SimGlove's documented model (drivers/sim/sim_glove.hpp: angle =
// flexion x flex_max 1.5708 rad for flex1 and flex2, x dip_max 1.2217 for flex3, the thumb's
// abduction flexion x 1.0472, the other fingers' spread x 0.3491 with spread 0; 200 Hz samples),
// the driver's worker period (2 ms) and the stand-in's float angles.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "drivers/monotonic_clock.hpp"
#include "drivers/senseglove/sgcore_api.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "hil/bench/glove_bench.hpp"
#include "tests/support/sgcore_shim/sim_glove_device.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::bench {
namespace {

using drivers::senseglove::SenseGloveConfig;
using drivers::senseglove::SenseGloveDriver;
using Flexion = sim::SimGlove::Flexion;

int allow(const char*, int) { return 0; }

/// A simulated DK1 behind the stand-in, a wearer following `profile(step)` and a thread stepping
/// the world every 1 ms against absolute deadlines (a late step is caught up, so the world's
/// time keeps the wall clock's pace).
struct GloveRig {
  GloveRig(double noise_rad, std::function<Flexion(long)> profile)
      : world(test::avatarOnlyWorld()),
        sim_glove(world, "sim/glove", config(noise_rad)),
        device(world, sim_glove, /*right=*/true),
        profile_(std::move(profile)) {
    stepper_ = std::thread([this] {
      drivers::TimeNs deadline = drivers::monotonicNs();
      for (long k = 0; !stop_.load(); ++k) {
        device.setHumanFlexion(profile_(k));
        device.step(1);
        deadline += 1'000'000;
        drivers::sleepUntilNs(deadline);
      }
    });
    // The wearer's hand is in the glove before the bench starts: its first sample (5 ms) taken.
    while (device.simState().time < 10'000'000) drivers::sleepNs(1'000'000);
  }
  ~GloveRig() {
    stop_.store(true);
    stepper_.join();
  }
  static sim::SimGloveConfig config(double noise_rad) {
    sim::SimGloveConfig c;
    c.noise_rad = noise_rad;
    return c;
  }
  static SenseGloveConfig driverConfig() {
    SenseGloveConfig c;
    c.uri = "senseglove://right";
    c.access_fn = &allow;
    c.list_ports = [] { return std::vector<std::string>{"/dev/ttyACM0"}; };
    return c;
  }

  sim::World world;
  sim::SimGlove sim_glove;
  sgcore_shim::SimGloveDevice device;

 private:
  std::function<Flexion(long)> profile_;
  std::atomic<bool> stop_{false};
  std::thread stepper_;
};

/// The whitespace-separated fields of the first line starting with `key`.
std::vector<std::string> line(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string l;
  while (std::getline(in, l)) {
    if (l.rfind(key + " ", 0) == 0) {
      std::istringstream fields(l);
      std::vector<std::string> out;
      for (std::string f; fields >> f;) out.push_back(f);
      return out;
    }
  }
  return {};
}

double num(const std::vector<std::string>& fields, std::size_t i) {
  return i < fields.size() ? std::stod(fields[i]) : std::nan("");
}

TEST(GloveBench, RangesAreTheWearersFlexionTimesTheGlovesScales) {
  // Each finger dwells 100 steps at `lo`, ramps to `hi` over 200, dwells 100, ramps back
  // over 200: every 600 steps both extremes are held long enough for 200 Hz samples.
  constexpr Flexion lo{0.1, 0.0, 0.2, 0.3, 0.5};
  constexpr Flexion hi{0.9, 1.0, 0.6, 0.3, 1.0};
  GloveRig rig(0.0, [&](long k) {
    const long p = k % 600;
    const double a = p < 100   ? 0.0
                     : p < 300 ? (p - 100) / 200.0
                     : p < 400 ? 1.0
                               : (600 - p) / 200.0;
    Flexion f{};
    for (std::size_t i = 0; i < f.size(); ++i) f[i] = lo[i] + a * (hi[i] - lo[i]);
    return f;
  });
  SenseGloveDriver glove("bench/glove", GloveRig::driverConfig());
  GloveBenchOptions o;
  o.duration_s = 1.5;
  std::ostringstream out, err;
  const int rc = runGloveBench(glove, "senseglove://right", o, out, err);
  ASSERT_EQ(rc, 0) << out.str() << err.str();
  const std::string text = out.str();
  // Scales per joint (abduction, flex1, flex2, flex3): the thumb's abduction follows its
  // flexion; the others' is the spread (0).
  constexpr double kFlex = 1.5708, kDip = 1.2217, kOpp = 1.0472;
  for (std::size_t f = 0; f < 5; ++f) {
    const std::vector<std::string> l = line(text, "finger " + std::to_string(f));
    ASSERT_EQ(l.size(), 3u + 4u * 3u) << text;
    const double scale[4] = {f == 0 ? kOpp : 0.0, kFlex, kFlex, kDip};
    for (std::size_t j = 0; j < 4; ++j) {
      // "<joint>_rad min max" at fields 3 + 3 j (1e-5: the output's 5 decimals, float angles)
      EXPECT_NEAR(num(l, 4 + 3 * j), lo[f] * scale[j], 1e-5) << text;
      EXPECT_NEAR(num(l, 5 + 3 * j), hi[f] * scale[j], 1e-5) << text;
    }
  }
  // The driver's worker asks SGCore every 2 ms (sleeping to 2 ms after each start): no interval
  // is shorter, and the mean is 2 ms plus its wake-up lateness.
  const std::vector<std::string> interval = line(text, "interval_ms");
  EXPECT_GE(num(interval, 2), 1.9) << text;
  EXPECT_LE(num(interval, 2), 2.6) << text;
  const double rate = num(line(text, "rate_hz"), 1);
  EXPECT_NEAR(rate, 1000.0 / num(interval, 2), 0.1 * rate) << text;
  EXPECT_EQ(line(text, "not_ok_reads"), (std::vector<std::string>{"not_ok_reads", "0"}));
  EXPECT_NE(text.find("brakes not commanded"), std::string::npos) << text;
  // Only the driver's first "all released" and SGCore's StopFeedback at shutdown: no brake.
  EXPECT_EQ(rig.device.hapticsReceived(), 2);
  EXPECT_EQ(rig.device.lastLevels(), (std::array<int, 5>{0, 0, 0, 0, 0}));
}

TEST(GloveBench, BrakesOnRequestHoldEachFingerWhileTheWearerCloses) {
  // The wearer closes every finger from open to a fist over 10 s (0.1 per second: flex1 gains
  // 0.1 x 1.5708 x 0.5 = 0.0785 rad in a 0.5 s hold, unbraked). A brake engages at the glove's
  // next 5 ms sample and then holds the flexion where it was; so while the driver reports it
  // engaged, flex1 gains at most the motion of the samples in flight (< 15 ms x 0.157 rad/s =
  // 0.0024 rad) plus the noise between two readings (2 x 3.5 sigma x 0.002 rad): < 0.02 rad.
  GloveRig rig(0.002, [](long k) {
    const double a = std::min(1.0, static_cast<double>(k) * 1e-4);
    return Flexion{a, a, a, a, a};
  });
  SenseGloveDriver glove("bench/glove", GloveRig::driverConfig());
  GloveBenchOptions o;
  o.duration_s = 0.5;
  o.brakes = true;
  std::ostringstream out, err;
  const int rc = runGloveBench(glove, "senseglove://right", o, out, err);
  ASSERT_EQ(rc, 0) << out.str() << err.str();
  const std::string text = out.str();
  std::printf("%s", text.c_str());  // the report, for the log
  const char* names[5] = {"thumb", "index", "middle", "ring", "pinky"};
  for (std::size_t f = 0; f < 5; ++f) {
    const std::vector<std::string> l = line(text, "brake " + std::to_string(f));
    ASSERT_EQ(l.size(), 9u) << text;
    EXPECT_EQ(l[2], names[f]);
    EXPECT_LT(num(l, 4), 50.0) << text;  // engaged_ms: a worker cycle or two
    EXPECT_GE(num(l, 6), 0.0) << text;
    EXPECT_LT(num(l, 6), 0.02) << text;  // flex1_gain_rad, against 0.0785 unbraked
    EXPECT_LT(num(l, 8), 50.0) << text;  // released_ms
  }
  // The glove got "all released" once at the start, one engage and one release per finger,
  // and StopFeedback at shutdown.
  EXPECT_EQ(rig.device.hapticsReceived(), 12);
  EXPECT_EQ(rig.device.lastLevels(), (std::array<int, 5>{0, 0, 0, 0, 0}));
  // With sensor noise every glove sample differs: the updates are the glove's 200 Hz.
  const double updates = num(line(text, "updates"), 3);
  EXPECT_NEAR(updates, 200.0, 20.0) << text;
  EXPECT_NE(text.find("vibration not commanded"), std::string::npos);
}

TEST(GloveBench, AGloveThatCannotBeConfiguredIsExit2) {
  GloveRig rig(0.0, [](long) { return Flexion{}; });
  sgcore_shim::SimGloveDevice::setSenseComRunning(false);
  SenseGloveDriver glove("bench/glove", GloveRig::driverConfig());
  std::ostringstream out, err;
  EXPECT_EQ(runGloveBench(glove, "senseglove://right", GloveBenchOptions{}, out, err), 2);
  sgcore_shim::SimGloveDevice::setSenseComRunning(true);
  EXPECT_EQ(err.str().rfind("hil: bench: senseglove://right: ", 0), 0u) << err.str();
  EXPECT_NE(err.str().find("SenseCom is not running"), std::string::npos) << err.str();
  EXPECT_EQ(out.str().find("samples"), std::string::npos);
}

}  // namespace
}  // namespace hil::bench
