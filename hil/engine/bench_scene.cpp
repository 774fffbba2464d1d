// The scene in a recording (hil/record/scene.hpp; hil/record/README.md, "The scene"): what
// Foxglove's 3D panel needs to show the run.
//
// Set-up (openScene, before the loop): the assemblies' URDF files become attachments; every
// named body of the worlds (URDF links, world-file objects; sim::BodyAnchor) becomes a frame
// under "world", and so does every unnamed collision object with shapes (a SimHand's finger
// pads: "collision#<index>"); each collision primitive becomes a shape of its frame's entity.
// Static frames and the entities are written at t = 0 and again every second.
//
// Run: at the scene rate, the moving frames are posed from a pose sample of the worlds,
// X_WF = X_WO * X_OF (the collision object's pose and the frame's fixed place on it), and the
// solver's contact points are written with their normal forces. A lockstep run samples the
// worlds itself (its one thread is the loop, as for the signals); a real-time run takes the
// sample the world loop publishes with every frame, on the supervisor, so no loop waits for it.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include "hil/engine/bench.hpp"

namespace hil::engine {

namespace fs = std::filesystem;

namespace {

record::ScenePose toScenePose(const Isometry3d& X) noexcept {
  Eigen::Quaterniond q(Eigen::Matrix3d(X.linear()));
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one of the two signs, always the same
  const Vector3d& p = X.translation();
  return {{p.x(), p.y(), p.z()}, {q.x(), q.y(), q.z(), q.w()}};
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SetupError("recording: cannot read '" + path + "' to attach it");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Colours of the shapes, as the report draws them (hil/render/scene.hpp's palette), 0..1.
constexpr record::SceneColor kAvatarArm{0.91, 0.91, 0.93, 1.0};
constexpr record::SceneColor kOperatorArm{0.77, 0.82, 0.91, 1.0};
constexpr record::SceneColor kHand{0.28, 0.28, 0.31, 1.0};
constexpr record::SceneColor kFinger{0.19, 0.19, 0.21, 1.0};
constexpr record::SceneColor kStatic{0.43, 0.51, 0.65, 1.0};
constexpr record::SceneColor kTable{0.62, 0.45, 0.28, 1.0};
constexpr record::SceneColor kObjects[] = {{0.78, 0.24, 0.20, 1.0}, {0.20, 0.43, 0.78, 1.0},
                                           {0.90, 0.75, 0.16, 1.0}, {0.24, 0.67, 0.35, 1.0},
                                           {0.59, 0.31, 0.75, 1.0}, {0.90, 0.51, 0.16, 1.0}};

/// Collects every collision primitive as a shape of its frame's entity.
class ShapeCollector final : public sim::ShapeVisitor {
 public:
  ShapeCollector(const std::map<std::string, Isometry3d>& X_WB, const sim::PoseSample& at)
      : X_WB_(X_WB), at_(at) {}

  void shape(const sim::ShapeOwner& owner, const sim::ShapePrimitive& s) override {
    std::string frame;
    Isometry3d X_WF;
    if (!owner.name.empty() && X_WB_.count(std::string(owner.name)) != 0) {
      frame = std::string(owner.name);
      X_WF = X_WB_.at(frame);
    } else {
      frame = "collision#" + std::to_string(owner.object);
      X_WF = at_.X_WO[static_cast<std::size_t>(owner.object)];
      unnamed.insert(owner.object);
    }
    const auto [it, added] = index_.try_emplace(frame, entities.size());
    if (added) {
      record::SceneEntityShapes e;
      e.frame = frame;
      e.metadata.emplace_back("kind", kindName(owner.kind));
      entities.push_back(std::move(e));
    }
    record::SceneEntityShapes& entity = entities[it->second];
    const record::SceneColor color = colourOf(owner);
    const Isometry3d X_FP = X_WF.inverse() * s.X_WP;
    // Foxglove's cylinders run along their z: turn the primitive's axis onto it.
    Isometry3d R_axis = Isometry3d::Identity();
    if (s.axis == 0) R_axis.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).matrix();
    if (s.axis == 1) R_axis.linear() = Eigen::AngleAxisd(-M_PI / 2, Vector3d::UnitX()).matrix();
    using P = sim::ShapePrimitive::Kind;
    using S = record::SceneShape::Kind;
    const auto add = [&](S kind, const Isometry3d& X, const Vector3d& size) {
      record::SceneShape shape;
      shape.kind = kind;
      shape.pose = toScenePose(X);
      shape.size = {size.x(), size.y(), size.z()};
      shape.color = color;
      entity.shapes.push_back(std::move(shape));
    };
    const double d = 2.0 * s.radius;
    switch (s.kind) {
      case P::kBox:
      case P::kOther: add(S::kCube, X_FP, 2.0 * s.half_extents); break;
      case P::kSphere: add(S::kSphere, X_FP, Vector3d(d, d, d)); break;
      case P::kCylinder:
        add(S::kCylinder, X_FP * R_axis, Vector3d(d, d, 2.0 * s.half_length));
        break;
      case P::kCapsule: {
        // No capsule in Foxglove: a cylinder and a sphere at each end.
        add(S::kCylinder, X_FP * R_axis, Vector3d(d, d, 2.0 * s.half_length));
        for (const double end : {-1.0, 1.0}) {
          Isometry3d X = X_FP;
          X.translation() += X_FP.linear().col(s.axis) * (end * s.half_length);
          add(S::kSphere, X, Vector3d(d, d, d));
        }
        break;
      }
      case P::kConvexMesh: {
        add(S::kTriangles, X_FP, Vector3d::Zero());
        auto& points = entity.shapes.back().points;
        points.reserve(s.triangles.size());
        for (const Vector3d& v : s.triangles) points.push_back({v.x(), v.y(), v.z()});
        break;
      }
    }
  }

  std::vector<record::SceneEntityShapes> entities;
  std::set<int> unnamed;  // collision objects without a named body: their own frames

 private:
  static std::string kindName(sim::ShapeOwner::Kind k) {
    switch (k) {
      case sim::ShapeOwner::Kind::kStatic: return "static";
      case sim::ShapeOwner::Kind::kArmLink: return "arm link";
      case sim::ShapeOwner::Kind::kObject: return "object";
      case sim::ShapeOwner::Kind::kSensing: return "sensing";
      case sim::ShapeOwner::Kind::kOther: return "other";
    }
    return "other";
  }
  record::SceneColor colourOf(const sim::ShapeOwner& owner) {
    using K = sim::ShapeOwner::Kind;
    switch (owner.kind) {
      case K::kArmLink:
        if (owner.link == sim::kArmJoints) return kHand;
        return owner.name.starts_with("operator/") ? kOperatorArm : kAvatarArm;
      case K::kSensing: return kFinger;
      case K::kOther: return kStatic;
      case K::kStatic:
        if (owner.name == "table") return kTable;
        if (owner.name.find('/') != std::string_view::npos || owner.name.empty()) return kStatic;
        return objectColour(owner.name);
      case K::kObject: return objectColour(owner.name);
    }
    return kStatic;
  }
  record::SceneColor objectColour(std::string_view name) {
    const auto [it, added] = object_colour_.try_emplace(std::string(name), object_colour_.size());
    return kObjects[it->second % std::size(kObjects)];
  }

  const std::map<std::string, Isometry3d>& X_WB_;
  const sim::PoseSample& at_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, std::size_t> object_colour_;
};

}  // namespace

void Bench::openScene(const RunOptions& options) {
  if (options.scene_rate_hz <= 0.0) return;
  scene_period_ = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::llround(1000.0 / options.scene_rate_hz)));
  record::McapWriter& writer = recorder_->writer();

  // The URDFs, as the files are: what a viewer's URDF layer loads (link names unscoped).
  std::set<std::string> attached;
  for (const sim::AssemblyDescription& a : world_desc_.assemblies) {
    const std::string name =
        (a.name.empty() ? fs::path(a.urdf_path).stem().string() : a.name) + ".urdf";
    if (!attached.insert(name).second) continue;
    writer.addAttachment(name, "application/xml", readFile(a.urdf_path));
  }

  sim::PoseSample at;
  view_.preparePoseSample(at, 0);
  view_.samplePoses(at);
  std::vector<std::pair<std::string, record::ScenePose>> static_frames;
  std::vector<std::string> moving;
  std::map<std::string, Isometry3d> X_WB;
  for (const sim::BodyAnchor& b : view_.bodyAnchors()) {
    if (X_WB.count(b.name) != 0) continue;  // a name twice (two worlds): the first one
    if (!b.moving) {
      static_frames.emplace_back(b.name, toScenePose(b.X_WB));
    } else if (b.object >= 0) {
      moving.push_back(b.name);
      scene_frames_.push_back({static_cast<std::size_t>(b.object), b.X_OB});
    } else {
      continue;  // a moving link whose group has no collider: not in a pose sample
    }
    X_WB.emplace(b.name, b.X_WB);
  }
  ShapeCollector shapes(X_WB, at);
  view_.visitShapes(shapes);
  for (const int o : shapes.unnamed) {
    moving.push_back("collision#" + std::to_string(o));
    scene_frames_.push_back({static_cast<std::size_t>(o), Isometry3d::Identity()});
  }

  constexpr std::size_t kMaxContacts = 256;  // what a pose sample holds (preparePoseSample)
  scene_ = std::make_unique<record::SceneRecorder>(writer, moving, kMaxContacts);
  scene_poses_.assign(scene_frames_.size(), record::ScenePose{});
  scene_contacts_.assign(kMaxContacts, record::SceneContact{});
  view_.preparePoseSample(scene_sample_, kMaxContacts);
  scene_static_next_ = kSceneStaticPeriodNs;
  if (!scene_->writeStatic(0, static_frames, shapes.entities)) {
    recording_failed_at_ = 0.0;
  }
}

void Bench::recordScene(TimeNs now, const sim::PoseSample& sample) noexcept {
  if (!scene_ || !std::isnan(recording_failed_at_) || !sample.valid) return;
  for (std::size_t i = 0; i < scene_frames_.size(); ++i) {
    const SceneFrame& f = scene_frames_[i];
    scene_poses_[i] = toScenePose(sample.X_WO[f.object] * f.X_OF);
  }
  std::size_t n = 0;
  for (std::size_t k = 0; k < sample.contact_count && n < scene_contacts_.size(); ++k) {
    const sim::ContactPointInfo& c = sample.contacts[k];
    if (c.sensing) continue;  // finger sensing shapes push nothing: no force to draw
    scene_contacts_[n++] = {
        {c.p_W.x(), c.p_W.y(), c.p_W.z()}, {c.n_W.x(), c.n_W.y(), c.n_W.z()}, c.normal_force};
  }
  // The static frames and the shapes again at the first scene instant of every second.
  const bool repeat = now >= scene_static_next_;
  if (repeat) scene_static_next_ += kSceneStaticPeriodNs;
  if ((repeat && !scene_->repeatStatic(now)) || !scene_->recordTransforms(now, scene_poses_) ||
      !scene_->recordContacts(now, std::span(scene_contacts_.data(), n))) {
    recording_failed_at_ = static_cast<double>(now) * 1e-9;
  }
}

}  // namespace hil::engine
