// Cost and size of recording a bimanual run: 4 arms (operator and avatar, left and right) x
// {q, dq, tau_c} (7 values each) at 1 kHz, plus 4 wrist wrenches (6 values) at their 500 Hz
// sensor rate: 14 000 messages per simulated second. One benchmark iteration records one
// simulated second.
//
//   BM_RecordToMemory  the recorder's own cost (formatting, MCAP framing, CRCs, indexes) into a
//                      MemorySink emptied after each iteration;
//   BM_RecordToFile    the same into a file in the temp directory (adds write(2) per chunk).
//   BM_SceneToMemory   one simulated second of the scene at 50 Hz as a bimanual run has it
//                      (84 moving frames, 24 contacts; SceneRecorder's formatting and framing)
//                      into a MemorySink.
// Counters: items_per_second = messages per wall-clock second; bytes_per_sim_s = file size per
// simulated second; sim_s_per_s = simulated seconds recorded per wall-clock second.
//
// Values are pseudo-random doubles with full 17-digit text, the worst case for size; real
// signals (quantised encoders, zeros while idle) give shorter text.
#include <unistd.h>
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "hil/record/recorder.hpp"
#include "hil/record/scene.hpp"

namespace hil::record {
namespace {

struct SignalSet {
  std::vector<SignalHandle> joint;   // 12 signals of 7 values, 1 kHz
  std::vector<SignalHandle> wrench;  // 4 signals of 6 values, 500 Hz
};

SignalSet addBimanual(Recorder& rec) {
  SignalSet s;
  for (const char* station : {"operator", "avatar"}) {
    for (const char* side : {"left", "right"}) {
      const std::string arm = std::string(station) + "/" + side + "/arm/";
      s.joint.push_back(rec.addSignal(arm + "q", 7, "rad"));
      s.joint.push_back(rec.addSignal(arm + "dq", 7, "rad/s"));
      s.joint.push_back(rec.addSignal(arm + "tau_c", 7, "Nm"));
      s.wrench.push_back(
          rec.addSignal(std::string(station) + "/" + side + "/ft/wrench", 6, "N, Nm"));
    }
  }
  return s;
}

// A table of values to cycle through, so the loop measures recording, not a generator.
std::vector<double> valueTable() {
  std::vector<double> v(4096);
  std::uint64_t x = 0x9E3779B97F4A7C15ULL;
  for (double& d : v) {
    x = x * 6364136223846793005ULL + 1442695040888963407ULL;
    d = (static_cast<double>(x >> 11U) / 9007199254740992.0 - 0.5) * 4.0;  // [-2, 2)
  }
  return v;
}

// Records one simulated second starting at `t0`; returns false on any failure.
bool recordSecond(Recorder& rec, const SignalSet& s, const std::vector<double>& values,
                  std::int64_t t0, std::size_t& cursor) {
  bool ok = true;
  for (std::int64_t ms = 0; ms < 1000; ++ms) {
    const std::int64_t t = t0 + ms * 1'000'000;
    for (const SignalHandle h : s.joint) {
      cursor = (cursor + 7) % (values.size() - 8);
      ok = rec.record(h, t, std::span<const double>(values.data() + cursor, 7)) && ok;
    }
    if (ms % 2 == 0) {
      for (const SignalHandle h : s.wrench) {
        cursor = (cursor + 6) % (values.size() - 8);
        ok = rec.record(h, t, std::span<const double>(values.data() + cursor, 6)) && ok;
      }
    }
  }
  return ok;
}

void report(benchmark::State& state, const Recorder& rec, std::int64_t seconds) {
  state.SetItemsProcessed(seconds * 14'000);
  state.counters["bytes_per_sim_s"] = benchmark::Counter(
      static_cast<double>(rec.writer().counts().bytes) / static_cast<double>(seconds));
  state.counters["sim_s_per_s"] =
      benchmark::Counter(static_cast<double>(seconds), benchmark::Counter::kIsRate);
}

void BM_RecordToMemory(benchmark::State& state) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  auto rec = Recorder::toSink(std::move(sink));
  const SignalSet s = addBimanual(*rec);
  const std::vector<double> values = valueTable();
  std::size_t cursor = 0;
  std::int64_t seconds = 0;
  for (auto _ : state) {
    if (!recordSecond(*rec, s, values, seconds * 1'000'000'000, cursor)) {
      state.SkipWithError(rec->error().c_str());
      break;
    }
    ++seconds;
    mem->discard();  // keep memory flat; the writer still counts the bytes
  }
  report(state, *rec, seconds);
  (void)rec->close();
}
BENCHMARK(BM_RecordToMemory)->Unit(benchmark::kMillisecond);

void BM_SceneToMemory(benchmark::State& state) {
  auto sink = std::make_unique<MemorySink>();
  MemorySink* mem = sink.get();
  auto rec = Recorder::toSink(std::move(sink));
  std::vector<std::string> frames;
  for (int i = 0; i < 84; ++i) frames.push_back("avatar/right_panda_link" + std::to_string(i));
  SceneRecorder scene(rec->writer(), frames, 256);
  std::vector<ScenePose> poses(frames.size());
  std::vector<SceneContact> contacts(24);
  const std::vector<double> values = valueTable();
  std::size_t cursor = 0;
  std::int64_t seconds = 0;
  for (auto _ : state) {
    bool ok = true;
    for (std::int64_t k = 0; k < 50; ++k) {
      const std::int64_t t = seconds * 1'000'000'000 + k * 20'000'000;
      for (ScenePose& p : poses) {
        cursor = (cursor + 7) % (values.size() - 8);
        p.p = {values[cursor], values[cursor + 1], values[cursor + 2]};
        p.q = {values[cursor + 3] / 4, values[cursor + 4] / 4, values[cursor + 5] / 4, 0.9};
      }
      for (SceneContact& c : contacts) {
        cursor = (cursor + 4) % (values.size() - 8);
        c.p_W = {values[cursor], values[cursor + 1], values[cursor + 2]};
        c.force = std::abs(values[cursor + 3]) * 10.0;
      }
      ok = scene.recordTransforms(t, poses) && scene.recordContacts(t, contacts) && ok;
    }
    if (!ok) {
      state.SkipWithError(scene.error().c_str());
      break;
    }
    ++seconds;
    mem->discard();
  }
  state.SetItemsProcessed(seconds * 100);
  state.counters["bytes_per_sim_s"] = benchmark::Counter(
      static_cast<double>(rec->writer().counts().bytes) / static_cast<double>(seconds));
  state.counters["sim_s_per_s"] =
      benchmark::Counter(static_cast<double>(seconds), benchmark::Counter::kIsRate);
  (void)rec->close();
}
BENCHMARK(BM_SceneToMemory)->Unit(benchmark::kMillisecond);

void BM_RecordToFile(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() /
                    ("hil_record_bench_" + std::to_string(::getpid()) + ".mcap");
  {
    auto rec = Recorder::toFile(path.string());
    const SignalSet s = addBimanual(*rec);
    const std::vector<double> values = valueTable();
    std::size_t cursor = 0;
    std::int64_t seconds = 0;
    for (auto _ : state) {
      if (!recordSecond(*rec, s, values, seconds * 1'000'000'000, cursor)) {
        state.SkipWithError(rec->error().c_str());
        break;
      }
      ++seconds;
    }
    report(state, *rec, seconds);
    if (!rec->close()) state.SkipWithError(rec->error().c_str());
  }
  std::filesystem::remove(path);
}
BENCHMARK(BM_RecordToFile)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace hil::record

BENCHMARK_MAIN();
