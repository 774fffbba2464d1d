// The HTML of the report: one self-contained page per scenario (criteria, interactive plots with
// the embedded uPlot, key frames as data: URIs, the video next to it if one was made) and an
// index page for a run. Pure functions of their inputs; report_observer.hpp gathers the inputs.
//
// The pages need no network and no other file (except the optional MP4). Their script sets, on
// <body>, data-status="ok" and data-charts="<number drawn>" once every chart is drawn, and
// data-js-errors="<count>" with the messages in #js-errors when any script error happened (a
// listener installed before anything else runs): what tests/cli/report.sh checks in Chromium.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hil/engine/result.hpp"
#include "hil/report/series.hpp"
#include "hil/report/sweep.hpp"

namespace hil::report {

struct ChartSpec {
  std::string id;  ///< element id, [a-z0-9-]
  std::string title;
  std::string y_label;                           ///< with the unit, e.g. "error [mm]"
  std::vector<std::size_t> columns;              ///< of the SeriesStore
  std::optional<std::array<double, 2>> y_range;  ///< fixed y range, else automatic
  bool stepped{false};                           ///< enums and flags: steps, not slopes
  std::string note;                              ///< shown under the title
};

/// A vertical line on every chart: an event, or the moment a criterion failed.
struct Marker {
  double t{0.0};
  std::string label;
  bool failure{false};
};

struct KeyFrameImage {
  std::string view;  ///< e.g. "avatar head camera"
  std::string png;   ///< PNG bytes
};

struct KeyFrame {
  double t{0.0};
  std::string caption;
  bool failure{false};
  std::vector<KeyFrameImage> images;
};

struct PageData {
  engine::ScenarioResult result;
  std::string description;
  const SeriesStore* series{nullptr};
  std::vector<ChartSpec> charts;
  std::vector<Marker> markers;
  std::vector<KeyFrame> frames;
  std::string video_file;          ///< relative to the page, empty if none
  std::vector<std::string> notes;  ///< e.g. why there is no video
};

/// File name stem of a scenario's page and video: the name with every byte outside
/// [A-Za-z0-9._-] replaced by '_' ("" -> "scenario"). Index and pages agree through this.
[[nodiscard]] std::string reportFileStem(std::string_view scenario_name);

[[nodiscard]] std::string scenarioPageHtml(const PageData& page);

/// The index of a run: one row per result (pass/fail, criteria passed, times, the error of a
/// broken-off run), linking the scenario's page where `dir` has one. In a seed sweep each row
/// is named `name[seed=N]` and links `<stem>-seedN.html` (sweep.hpp).
[[nodiscard]] std::string reportIndexHtml(const std::filesystem::path& dir,
                                          const std::vector<engine::ScenarioResult>& results,
                                          RunNaming naming = {});
/// Writes `dir`/index.html (atomically, creating `dir`).
void writeReportIndex(const std::filesystem::path& dir,
                      const std::vector<engine::ScenarioResult>& results, RunNaming naming = {});

/// Text for HTML content and attribute values: & < > " ' escaped, invalid UTF-8 and control
/// bytes written as \xNN (hil/util/text.hpp).
[[nodiscard]] std::string htmlEscape(std::string_view text);

}  // namespace hil::report
