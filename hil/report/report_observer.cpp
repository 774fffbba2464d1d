#include "hil/report/report_observer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "drivers/sim/world.hpp"
#include "hil/render/camera.hpp"
#include "hil/render/png.hpp"
#include "hil/render/renderer.hpp"
#include "hil/render/scene.hpp"
#include "hil/render/video.hpp"
#include "hil/report/report_page.hpp"
#include "hil/report/series.hpp"
#include "hil/util/text.hpp"

namespace hil::report {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using engine::SignalBus;
using engine::SignalId;

/// How one plotted value is computed from the bus each cycle.
struct Probe {
  enum class Kind { kDistance3, kNorm3, kNorm, kMin, kNormalised, kScaled };
  Kind kind{Kind::kScaled};
  SignalId a, b;
  std::size_t index{0};
  double lo{0.0}, hi{1.0};  ///< kNormalised: the range mapped to [0, 1]
  double scale{1.0};

  [[nodiscard]] double value(const SignalBus& bus) const noexcept {
    const std::span<const double> va = bus.values(a);
    switch (kind) {
      case Kind::kDistance3: {
        const std::span<const double> vb = bus.values(b);
        if (va.size() < 3 || vb.size() < 3) return kNaN;
        const double dx = va[0] - vb[0], dy = va[1] - vb[1], dz = va[2] - vb[2];
        return scale * std::sqrt(dx * dx + dy * dy + dz * dz);
      }
      case Kind::kNorm3:
        if (va.size() < 3) return kNaN;
        return scale * std::sqrt(va[0] * va[0] + va[1] * va[1] + va[2] * va[2]);
      case Kind::kNorm: {
        double sum = 0.0;
        for (double x : va) sum += x * x;
        return scale * std::sqrt(sum);
      }
      case Kind::kMin: {
        double m = va.empty() ? kNaN : va[0];
        for (double x : va) m = std::min(m, x);
        return scale * m;
      }
      case Kind::kNormalised: return index < va.size() ? (va[index] - lo) / (hi - lo) : kNaN;
      case Kind::kScaled: return index < va.size() ? scale * va[index] : kNaN;
    }
    return kNaN;
  }
};

struct Snapshot {
  double t{0.0};
  render::Scene scene;
};

struct PendingFrame {
  double t{0.0};
  std::string caption;
  bool failure{false};
  bool end{false};
  render::Scene scene;
};

}  // namespace

struct ReportObserver::Impl {
  ReportOptions options;
  sim::WorldView worlds;                  ///< both stations' (lockstep runs read them)
  const sim::PoseSample* poses{nullptr};  ///< real-time runs: read these, not the worlds
  render::SceneTemplate shapes;           ///< real-time runs: captured at onStart
  std::string name, description;
  std::unique_ptr<SeriesStore> series;
  std::vector<Probe> probes;
  std::vector<double> values;
  std::vector<ChartSpec> charts;
  std::vector<Snapshot> snapshots;
  double snapshot_interval{0.1};
  double next_snapshot{0.0};
  std::vector<PendingFrame> event_frames;
  std::vector<Marker> event_markers;
  std::size_t events_seen{0};
  fs::path page, video;

  // --- set-up: which series exist in this scenario ---

  std::size_t add(std::string label, SeriesStore::Reduce reduce, Probe p) {
    probes.push_back(p);
    return series->addColumn(std::move(label), reduce);
  }

  void setUp(const scenario::Scenario& sc, const sim::WorldView& w, const SignalBus& bus) {
    using R = SeriesStore::Reduce;
    series = std::make_unique<SeriesStore>(1.0 / options.sample_hz, options.max_points);
    const char* sides[] = {"left", "right"};

    ChartSpec tracking{"tracking",
                       "Tracking error: avatar palm vs its command",
                       "error [mm]",
                       {},
                       std::nullopt,
                       false,
                       ""};
    for (const char* side : sides) {
      const std::string p = std::string("avatar/") + side + "/arm/";
      const SignalId pose = bus.find(p + "palm_pose"), goal = bus.find(p + "palm_pose_d");
      if (!pose.valid() || !goal.valid()) continue;
      tracking.columns.push_back(add(std::string("avatar/") + side, R::kMaxAbs,
                                     {Probe::Kind::kDistance3, pose, goal, 0, 0, 1, 1e3}));
    }
    charts.push_back(tracking);

    ChartSpec op{"operator-force",
                 "Operator-felt force",
                 "force [N]",
                 {},
                 std::nullopt,
                 false,
                 "The modelled hand's force on the handle and the operator wrist F/T force "
                 "(norms)."};
    for (const char* side : sides) {
      const std::string p = std::string("operator/") + side + "/";
      const SignalId human = bus.find(p + "human/force");
      if (human.valid()) {
        op.columns.push_back(
            add(p + "human/force", R::kMaxAbs, {Probe::Kind::kNorm3, human, {}, 0, 0, 1, 1.0}));
      }
      const SignalId ft = bus.find(p + "ft/wrench");
      if (ft.valid()) {
        op.columns.push_back(
            add(p + "ft/wrench", R::kMaxAbs, {Probe::Kind::kNorm3, ft, {}, 0, 0, 1, 1.0}));
      }
    }
    charts.push_back(op);

    ChartSpec av{"avatar-force",
                 "Avatar wrist force (F/T sensor)",
                 "force [N]",
                 {},
                 std::nullopt,
                 false,
                 ""};
    for (const char* side : sides) {
      const std::string p = std::string("avatar/") + side + "/ft/wrench";
      const SignalId ft = bus.find(p);
      if (ft.valid()) {
        av.columns.push_back(add(p, R::kMaxAbs, {Probe::Kind::kNorm3, ft, {}, 0, 0, 1, 1.0}));
      }
    }
    charts.push_back(av);

    for (const char* station : {"avatar", "operator"}) {
      for (const char* side : sides) {
        const std::string arm = std::string(station) + "/" + side;
        const SignalId q = bus.find(arm + "/arm/q");
        if (!q.valid()) continue;
        // The arm's limits from the world that holds it (its station's). A real arm has no
        // world model: plot radians instead of the share of the range.
        std::optional<sim::ArmInfo> info;
        for (const sim::World* world : w.worlds()) {
          if (world->hasBody(arm + "_panda_link0")) {
            info = world->armInfo(world->arm(arm + "_panda_link0"));
          }
        }
        ChartSpec c{"joints-" + std::string(station) + "-" + side,
                    "Joint positions within limits: " + arm,
                    info ? "position in range [0 = lower, 1 = upper limit]" : "q [rad]",
                    {},
                    std::nullopt,
                    false,
                    ""};
        if (info) c.y_range = std::array<double, 2>{-0.02, 1.02};
        for (std::size_t j = 0; j < 7; ++j) {
          Probe pr{info ? Probe::Kind::kNormalised : Probe::Kind::kScaled, q, {}, j, 0, 1, 1.0};
          if (info) {
            pr.lo = info->q_min[static_cast<Eigen::Index>(j)];
            pr.hi = info->q_max[static_cast<Eigen::Index>(j)];
          }
          c.columns.push_back(add(arm + " q" + std::to_string(j + 1), R::kLast, pr));
        }
        charts.push_back(c);
      }
    }

    // The controllers' terms (ctrl/*): which one pushes, and how hard (norms over the joints).
    for (const char* side : sides) {
      const std::string p = std::string("operator/") + side + "/ctrl/";
      ChartSpec c{std::string("ctrl-operator-") + side,
                  std::string("Operator controller terms: operator/") + side,
                  "torque norm [Nm]",
                  {},
                  std::nullopt,
                  false,
                  "tau_o = alpha tau_cmd + tau_h + tau_lo + tau_la + tau_no + tau_co (norms over "
                  "the 7 joints); alpha min: the smallest per-joint scale of tau_cmd (0 .. 1)."};
      for (const char* term : {"tau_cmd", "tau_h", "tau_lo", "tau_la", "tau_no", "tau_co"}) {
        const SignalId id = bus.find(p + term);
        if (!id.valid()) continue;
        c.columns.push_back(add(std::string(side) + " " + term, R::kMaxAbs,
                                {Probe::Kind::kNorm, id, {}, 0, 0, 1, 1.0}));
      }
      const SignalId alpha = bus.find(p + "alpha");
      if (alpha.valid()) {
        c.columns.push_back(add(std::string(side) + " alpha min", R::kLast,
                                {Probe::Kind::kMin, alpha, {}, 0, 0, 1, 1.0}));
      }
      charts.push_back(c);
    }
    // Fig. 6: the avatar's joint 1 as the operator side has it, measured (received over the
    // link, behind by the link and the avatar's execution lag) and predicted by the model.
    for (const char* side : sides) {
      const std::string p = std::string("operator/") + side + "/ctrl/";
      const SignalId measured = bus.find(p + "q_avatar"), predicted = bus.find(p + "q_avatar_pred");
      if (!measured.valid() || !predicted.valid()) continue;
      ChartSpec c{std::string("predictive-model-") + side,
                  std::string("Predictive avatar model (Fig. 6): avatar/") + side +
                      " q1 seen on the operator side",
                  "q1 [rad]",
                  {},
                  std::nullopt,
                  false,
                  "ctrl/q_avatar: the avatar's measured joint 1 as the operator controller "
                  "received it; ctrl/q_avatar_pred: the predictive model's joint 1 (a gap where "
                  "there is no prediction: model off, no avatar joints yet). The prediction runs "
                  "ahead of the measurement by the avatar's execution lag (the paper: up to "
                  "200 ms)."};
      c.columns.push_back(add(std::string(side) + " q1 measured", R::kLast,
                              {Probe::Kind::kScaled, measured, {}, 0, 0, 1, 1.0}));
      c.columns.push_back(add(std::string(side) + " q1 predicted", R::kLast,
                              {Probe::Kind::kScaled, predicted, {}, 0, 0, 1, 1.0}));
      charts.push_back(c);
    }
    // Fig. 7: the force along the palm normal (hand frame z) the operator's wrist F/T sensor
    // measures, on the paper's axis (+-15 N), where fig7-effort-* set the two controls beside
    // each other.
    {
      ChartSpec c{"palm-normal-force",
                  "Force along the palm normal (Fig. 7)",
                  "force [N]",
                  {},
                  std::array<double, 2>{-15.0, 15.0},
                  false,
                  "operator/*/ft/wrench[2]: the calibrated wrist F/T force along the palm normal "
                  "(hand frame z), what the paper's Fig. 7 plots (its axis: -15 .. 15 N) for the "
                  "same repetitive motion with its F/T-based control (\"Ours\") and with the "
                  "Panda's gravity compensation only (\"Panda\")."};
      for (const char* side : sides) {
        const SignalId ft = bus.find(std::string("operator/") + side + "/ft/wrench");
        if (!ft.valid()) continue;
        c.columns.push_back(add(std::string(side) + " palm normal", R::kLast,
                                {Probe::Kind::kScaled, ft, {}, 2, 0, 1, 1.0}));
      }
      charts.push_back(c);
    }
    for (const char* side : sides) {
      const std::string p = std::string("avatar/") + side + "/ctrl/";
      ChartSpec c{std::string("ctrl-avatar-") + side,
                  std::string("Avatar controller terms: avatar/") + side,
                  "torque norm [Nm]",
                  {},
                  std::nullopt,
                  false,
                  "tau_a = tau_cmd + tau_init + tau_na + tau_ca (norms over the 7 joints)."};
      for (const char* term : {"tau_cmd", "tau_init", "tau_na", "tau_ca"}) {
        const SignalId id = bus.find(p + term);
        if (!id.valid()) continue;
        c.columns.push_back(add(std::string(side) + " " + term, R::kMaxAbs,
                                {Probe::Kind::kNorm, id, {}, 0, 0, 1, 1.0}));
      }
      charts.push_back(c);
    }

    ChartSpec modes{"modes",
                    "Arm mode",
                    "mode",
                    {},
                    std::nullopt,
                    true,
                    "arm/mode: 0 other, 1 idle, 2 move, 3 guiding, 4 reflex, 5 user_stopped, "
                    "6 automatic_error_recovery. controller_mode: 0 hold, 1 init, 2 teleop, "
                    "3 stopped, 4 recovering."};
    for (const char* station : {"avatar", "operator"}) {
      for (const char* side : sides) {
        const std::string p = std::string(station) + "/" + side + "/arm/";
        for (const char* quantity : {"mode", "controller_mode"}) {
          const SignalId id = bus.find(p + quantity);
          if (!id.valid()) continue;
          modes.columns.push_back(
              add(p + quantity, R::kLast, {Probe::Kind::kScaled, id, {}, 0, 0, 1, 1.0}));
        }
      }
    }
    charts.push_back(modes);

    ChartSpec link{"link",
                   "Link delay (age of the newest message received)",
                   "delay [ms]",
                   {},
                   std::nullopt,
                   false,
                   ""};
    for (const char* direction : {"up", "down"}) {
      const std::string p = std::string("link/") + direction + "/delay";
      const SignalId id = bus.find(p);
      if (id.valid()) {
        link.columns.push_back(add(p, R::kMaxAbs, {Probe::Kind::kScaled, id, {}, 0, 0, 1, 1e3}));
      }
    }
    charts.push_back(link);
    std::erase_if(charts, [](const ChartSpec& c) { return c.columns.empty(); });
    values.assign(probes.size(), kNaN);

    name = sc.name;
    description = sc.description;
    worlds = w;
    if (poses && options.render) shapes = render::captureSceneTemplate(w);
    snapshot_interval = 1.0 / options.snapshot_hz;
    next_snapshot = 0.0;
    snapshots.clear();
    snapshots.reserve(options.max_snapshots);
  }

  [[nodiscard]] render::Scene scene() const {
    return poses ? render::poseScene(shapes, *poses) : render::captureScene(worlds);
  }

  void takeSnapshot(double t) {
    if (snapshots.size() == options.max_snapshots) {
      // Keep every other one and halve the rate: bounded, and still evenly spread.
      std::size_t out = 0;
      for (std::size_t i = 0; i < snapshots.size(); i += 2)
        snapshots[out++] = std::move(snapshots[i]);
      snapshots.resize(out);
      snapshot_interval *= 2.0;
      next_snapshot = snapshots.back().t + snapshot_interval;
      if (t < next_snapshot) return;
    }
    snapshots.push_back({t, scene()});
    next_snapshot += snapshot_interval;
    if (next_snapshot <= t) next_snapshot = t + snapshot_interval;
  }

  // --- the end ---

  [[nodiscard]] const Snapshot* nearest(double t) const {
    const Snapshot* best = nullptr;
    for (const Snapshot& s : snapshots) {
      if (!best || std::abs(s.t - t) < std::abs(best->t - t)) best = &s;
    }
    return best;
  }

  void finish(const engine::ScenarioResult& result) {
    if (!series) throw std::runtime_error("report: onFinish without onStart");
    series->flush();
    PageData page_data;
    page_data.result = result;
    page_data.description = description;
    page_data.series = series.get();
    page_data.charts = charts;
    page_data.markers = event_markers;

    std::vector<PendingFrame> frames;
    if (options.render) {
      if (!snapshots.empty())
        frames.push_back({snapshots.front().t, "start", false, false, snapshots.front().scene});
      for (PendingFrame& f : event_frames) frames.push_back(std::move(f));
      for (const engine::CriterionResult& c : result.criteria) {
        if (c.passed || !c.t) continue;
        if (const Snapshot* s = nearest(*c.t)) {
          frames.push_back(
              {s->t, "criterion " + c.id + " failed (at t = " + util::fixedNumber(*c.t, 3) + " s)",
               true, false, s->scene});
        }
      }
      frames.push_back({result.simulated_s, result.completed ? "end" : "the run broke off here",
                        !result.completed, true, scene()});
      std::stable_sort(frames.begin(), frames.end(),
                       [](const PendingFrame& a, const PendingFrame& b) { return a.t < b.t; });
    }
    for (const engine::CriterionResult& c : result.criteria) {
      if (!c.passed && c.t) page_data.markers.push_back({*c.t, c.id + " failed", true});
    }

    fs::create_directories(options.dir);
    const std::string stem = reportFileStem(name) + options.file_suffix;
    if (options.render) renderFrames(frames, page_data);
    if (options.render && options.video) makeVideo(stem, page_data);
    page = options.dir / (stem + ".html");
    util::writeFileAtomically(page, scenarioPageHtml(page_data));
  }

  void renderFrames(const std::vector<PendingFrame>& frames, PageData& page_data) {
    try {
      render::Renderer renderer(options.frame_width, options.frame_height);
      const std::vector<render::NamedCamera> cameras = render::standardCameras();
      render::Image image;
      for (const PendingFrame& f : frames) {
        KeyFrame k{f.t, f.caption, f.failure, {}};
        for (const render::NamedCamera& cam : cameras) {
          // The operator station is shown once, at the end; the avatar's views at every frame.
          if (cam.name == "operator" && !f.end) continue;
          renderer.render(f.scene, cam.camera, {}, image);
          k.images.push_back({cam.title, render::encodePng(image)});
        }
        page_data.frames.push_back(std::move(k));
      }
    } catch (const render::RenderError& e) {
      page_data.notes.push_back(std::string("Key frames not rendered: ") + e.what());
    }
  }

  void makeVideo(const std::string& stem, PageData& page_data) {
    if (!render::findFfmpeg()) {
      page_data.notes.push_back("No video: ffmpeg is not on the PATH.");
      return;
    }
    if (snapshots.size() < 2) return;
    const fs::path path = options.dir / (stem + ".mp4");
    try {
      render::Renderer renderer(options.video_width, options.video_height);
      render::VideoWriter writer(path, options.video_width, options.video_height,
                                 1.0 / snapshot_interval);
      render::Image image;
      const render::Camera cam = render::overviewCamera();
      for (const Snapshot& s : snapshots) {
        renderer.render(s.scene, cam, {}, image);
        if (!writer.addFrame(image)) break;
      }
      if (writer.close()) {
        video = path;
        page_data.video_file = path.filename().string();
      } else {
        page_data.notes.push_back("No video: " + writer.error());
      }
    } catch (const render::RenderError& e) {
      page_data.notes.push_back(std::string("No video: ") + e.what());
    }
  }
};

ReportObserver::ReportObserver(ReportOptions options) : impl_(std::make_unique<Impl>()) {
  if (!(options.sample_hz > 0.0) || !(options.snapshot_hz > 0.0) || options.max_snapshots < 2) {
    throw std::invalid_argument(
        "report: sample_hz and snapshot_hz must be > 0, max_snapshots >= 2");
  }
  impl_->options = std::move(options);
}

ReportObserver::~ReportObserver() = default;

void ReportObserver::onStart(const scenario::Scenario& scenario, const sim::WorldView& worlds,
                             const engine::SignalBus& bus) {
  impl_->setUp(scenario, worlds, bus);
  if (impl_->options.render) impl_->takeSnapshot(0.0);
}

void ReportObserver::usePoseSamples(const sim::PoseSample* poses) { impl_->poses = poses; }

void ReportObserver::onCycle(double t, const engine::SignalBus& bus) {
  Impl& r = *impl_;
  for (std::size_t i = 0; i < r.probes.size(); ++i) r.values[i] = r.probes[i].value(bus);
  r.series->add(t, r.values);
  if (r.options.render && t >= r.next_snapshot) r.takeSnapshot(t);
}

void ReportObserver::onEvent(const std::string& id, double t) {
  Impl& r = *impl_;
  r.event_markers.push_back({t, id, false});
  ++r.events_seen;
  if (!r.options.render || r.event_frames.size() >= r.options.max_key_frames) return;
  r.event_frames.push_back({t, "event " + id, false, false, r.scene()});
}

void ReportObserver::onFinish(const engine::ScenarioResult& result) { impl_->finish(result); }

const fs::path& ReportObserver::pagePath() const noexcept { return impl_->page; }
const fs::path& ReportObserver::videoPath() const noexcept { return impl_->video; }

}  // namespace hil::report
