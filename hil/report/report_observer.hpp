// `hil run --report DIR`: a RunObserver that watches one scenario and writes its HTML page.
//
// During the run (cheap, on the loop): each cycle the key signals are reduced into decimated
// series (series.hpp; 50 Hz, bounded); every 100 ms of simulated time, and at each event, the
// world's geometry is captured as a render::Scene (a few hundred bytes per body, no pixels).
// In a real-time run (usePoseSamples) the shapes are captured once at onStart and posed from
// the sampled poses after that: the world, stepping on its own thread, is never read.
// At the end (onFinish, off the loop): the key frames are rendered (start, each event, the
// moment each failed criterion failed, the end) from two cameras, an MP4 of the whole run is
// made from the snapshots when ffmpeg is on the PATH, and DIR/<stem>.html is written
// (report_page.hpp; stem = reportFileStem(scenario name) + file_suffix).
//
// Plotted (where the scenario has the signal; names from hil/scenario/signals.hpp):
//   tracking error   |avatar/<side>/arm/palm_pose[0..2] - palm_pose_d[0..2]| [mm]
//   operator force   |operator/<side>/human/force|, |operator/<side>/ft/wrench[0..2]| [N]
//   avatar force     |avatar/<side>/ft/wrench[0..2]| [N]
//   joints           per arm, (q - q_min) / (q_max - q_min) from the world's URDF limits
//   modes            <station>/<side>/arm/mode, avatar/<side>/arm/controller_mode
//   link             link/up|down/delay [ms]
//
// Memory: the series keep at most max_points points per column and the snapshots at most
// max_snapshots scenes (both halve their rate when full), the event frames at most
// max_key_frames scenes, whatever the run's length.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "hil/engine/run_observer.hpp"

namespace hil::report {

struct ReportOptions {
  std::filesystem::path dir;  ///< where the page (and video) go; created if missing
  /// Added to the file stem of the page and video: "-seedN" in a seed sweep (sweep.hpp), so
  /// the runs of one scenario do not overwrite each other; "" otherwise.
  std::string file_suffix;
  double sample_hz{50.0};         ///< plot points per second (before any halving)
  std::size_t max_points{30000};  ///< per series: 10 min at 50 Hz before the rate halves
  double snapshot_hz{10.0};       ///< scene snapshots per second (failure frames, the video)
  std::size_t max_snapshots{600};
  std::size_t max_key_frames{24};  ///< event frames kept (the first ones)
  bool render{true};               ///< false: no frames, no video (plots and criteria only)
  int frame_width{640};            ///< key frames
  int frame_height{480};
  bool video{true};  ///< an MP4 when ffmpeg is on the PATH
  int video_width{480};
  int video_height{360};
};

class ReportObserver final : public engine::RunObserver {
 public:
  explicit ReportObserver(ReportOptions options);
  ~ReportObserver() override;
  ReportObserver(const ReportObserver&) = delete;
  ReportObserver& operator=(const ReportObserver&) = delete;

  void usePoseSamples(const sim::PoseSample* poses) override;
  void onStart(const scenario::Scenario& scenario, const sim::WorldView& worlds,
               const engine::SignalBus& bus) override;
  void onCycle(double t, const engine::SignalBus& bus) override;
  void onEvent(const std::string& id, double t) override;
  /// Renders and writes the page. @throws std::runtime_error if the page cannot be written
  /// (the engine turns that into a figure of the result; the run's verdict stands).
  void onFinish(const engine::ScenarioResult& result) override;

  /// The page written by onFinish (empty before).
  [[nodiscard]] const std::filesystem::path& pagePath() const noexcept;
  /// The video written by onFinish (empty if none).
  [[nodiscard]] const std::filesystem::path& videoPath() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hil::report
