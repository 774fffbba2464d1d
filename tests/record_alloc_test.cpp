// Recording allocates nothing per message once warmed up: the sample is formatted into the
// recorder's buffer and appended to the writer's preallocated chunk buffer. Writing a chunk may
// allocate for the chunk index (one entry per chunk, kept for the summary), a bounded number of
// times per chunk, never per message.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hil/record/recorder.hpp"
#include "hil/record/scene.hpp"
#include "tests/support/alloc_counter.hpp"

namespace hil::record {
namespace {

constexpr std::int64_t kMs = 1'000'000;

struct Bench {
  std::unique_ptr<Recorder> rec = Recorder::toSink(std::make_unique<MemorySink>());
  SignalHandle q = rec->addSignal("avatar/right/arm/q", 7, "rad");
  SignalHandle wrench = rec->addSignal("avatar/right/ft/wrench", 6, "N, Nm");
  SignalHandle mode = rec->addSignal("avatar/right/arm/mode", 1, "enum");
  std::array<double, 7> q_v{0.1, -0.2, 0.3, -1.9, 0.05, 1.7, 0.8};
  std::array<double, 6> w_v{1.5, -2.25, 9.81, 0.01, -0.02, 0.003};

  // Records [from, to) ms; returns false on any failure.
  bool run(std::int64_t from, std::int64_t to) {
    bool ok = true;
    for (std::int64_t ms = from; ms < to; ++ms) {
      q_v[0] = static_cast<double>(ms) * 1e-3;  // changing text length, not a constant
      ok = rec->record(q, ms * kMs, q_v) && ok;
      if (ms % 2 == 0) ok = rec->record(wrench, ms * kMs, w_v) && ok;
      if (ms % 10 == 0) ok = rec->record(mode, ms * kMs, 2.0) && ok;
    }
    return ok;
  }
};

TEST(RecordAlloc, NoAllocationPerMessage) {
  ASSERT_TRUE(hil::test::allocationCountingActive());
  Bench b;
  ASSERT_TRUE(b.run(0, 2500));  // two chunks written: per-channel indexes at full size
  std::size_t inside = 0;
  {
    hil::test::AllocationCounter counter;
    // 2.5 s .. 2.99 s: inside the third chunk (chunks cover whole seconds of log time).
    const bool ok = b.run(2500, 2990);
    inside = counter.allocations();
    ASSERT_TRUE(ok);
  }
  EXPECT_EQ(inside, 0U) << "allocations while recording 490 ms (~750 messages)";
}

TEST(RecordAlloc, BoundedAllocationsPerChunk) {
  Bench b;
  ASSERT_TRUE(b.run(0, 2000));
  std::size_t n = 0;
  {
    hil::test::AllocationCounter counter;
    const bool ok = b.run(2000, 12'000);  // ten more chunks, 16 000 messages
    n = counter.allocations();
    ASSERT_TRUE(ok);
  }
  // Per chunk: its message-index offsets (one vector), plus the chunk-index list's occasional
  // doubling. Not per message: 16 000 messages.
  EXPECT_LE(n, 10U * 2U) << "allocations over ten chunks";
  EXPECT_TRUE(b.rec->close());
}

// The scene: 80 moving frames and 40 contacts at 50 Hz beside the signals, nothing allocated
// inside a chunk.
TEST(RecordAlloc, NoAllocationPerSceneMessage) {
  ASSERT_TRUE(hil::test::allocationCountingActive());
  Bench b;
  std::vector<std::string> frames;
  for (int i = 0; i < 80; ++i) frames.push_back("avatar/link" + std::to_string(i));
  SceneRecorder scene(b.rec->writer(), frames, 256);
  std::vector<ScenePose> poses(frames.size());
  std::vector<SceneContact> contacts(40);
  const auto run = [&](std::int64_t from, std::int64_t to) {
    bool ok = b.run(from, to);
    for (std::int64_t ms = from; ms < to; ++ms) {
      if (ms % 20 != 0) continue;
      for (std::size_t i = 0; i < poses.size(); ++i) {
        poses[i].p = {static_cast<double>(ms) * 1e-4, -0.123456789,
                      1.0 / static_cast<double>(i + 3)};
        poses[i].q = {0.0, 0.0, std::sin(0.001 * static_cast<double>(ms)),
                      std::cos(0.001 * static_cast<double>(ms))};
      }
      for (SceneContact& c : contacts) c.force = static_cast<double>(ms) * 1e-3;
      ok = scene.recordTransforms(ms * kMs, poses) && ok;
      ok = scene.recordContacts(ms * kMs, contacts) && ok;
    }
    return ok;
  };
  ASSERT_TRUE(run(0, 2500)) << scene.error();
  std::size_t inside = 0;
  {
    hil::test::AllocationCounter counter;
    const bool ok = run(2500, 2990);
    inside = counter.allocations();
    ASSERT_TRUE(ok) << scene.error();
  }
  EXPECT_EQ(inside, 0U) << "allocations while recording 490 ms with the scene";
}

}  // namespace
}  // namespace hil::record
