#include "hil/render/scene.hpp"

#include <string>
#include <string_view>

#include "drivers/sim/world.hpp"

namespace hil::render {

namespace {

/// Whether a contact point is drawn: solver contacts with at least the options' force.
bool drawn(const sim::ContactPointInfo& c, const CaptureOptions& options) {
  return !c.sensing && c.normal_force >= options.min_contact_force;
}

class Collector final : public sim::ShapeVisitor, public sim::ContactVisitor {
 public:
  Collector(Scene& scene, const CaptureOptions& options) : scene_(scene), options_(options) {}
  /// For a template: parked objects too, and each primitive's object and pose in it.
  Collector(SceneTemplate& t, const sim::PoseSample& at)
      : scene_(t.scene), options_(kTemplateOptions), template_(&t), at_(&at) {}

  void shape(const sim::ShapeOwner& owner, const sim::ShapePrimitive& s) override {
    // The colour first: objects are coloured in the world's order, parked ones counted, so an
    // object keeps its colour when another one is spawned.
    const Rgb colour = colourOf(owner);
    if (owner.parked && !template_) return;
    Primitive p;
    p.X_WP = s.X_WP;
    p.half_extents = s.half_extents;
    p.radius = s.radius;
    p.half_length = s.half_length;
    p.axis = s.axis;
    using K = sim::ShapePrimitive::Kind;
    switch (s.kind) {
      case K::kBox: p.kind = Primitive::Kind::kBox; break;
      case K::kCylinder: p.kind = Primitive::Kind::kCylinder; break;
      case K::kSphere: p.kind = Primitive::Kind::kSphere; break;
      case K::kCapsule: p.kind = Primitive::Kind::kCapsule; break;
      case K::kOther: p.kind = Primitive::Kind::kBox; break;  // its bounding box
      case K::kConvexMesh: {
        p.kind = Primitive::Kind::kMesh;
        auto tri = std::make_shared<std::vector<Eigen::Vector3f>>();
        tri->reserve(s.triangles.size());
        for (const Eigen::Vector3d& v : s.triangles) tri->push_back(v.cast<float>());
        p.triangles = std::move(tri);
        break;
      }
    }
    p.colour = colour;
    if (template_) {
      template_->object.push_back(owner.object);
      template_->X_OP.push_back(at_->X_WO[static_cast<std::size_t>(owner.object)].inverse() *
                                p.X_WP);
    }
    scene_.primitives.push_back(std::move(p));
  }

  void contact(const sim::ContactPointInfo& c) override {
    if (!drawn(c, options_)) return;
    scene_.contacts.push_back({c.p_W, c.n_W, c.normal_force});
  }

 private:
  Rgb colourOf(const sim::ShapeOwner& owner) {
    using K = sim::ShapeOwner::Kind;
    switch (owner.kind) {
      case K::kArmLink:
        if (owner.link == sim::kArmJoints) return palette::kHand;
        return owner.name.starts_with("operator/") ? palette::kOperatorArm : palette::kAvatarArm;
      case K::kSensing: return palette::kFinger;
      case K::kOther: return palette::kStatic;
      case K::kStatic:
        if (owner.name == "table") return palette::kTable;
        // Static URDF links are scoped ("avatar/torso"); an unscoped static body is a world-file
        // object (a fixed obstacle) and gets an object colour.
        if (owner.name.find('/') != std::string_view::npos || owner.name.empty()) {
          return palette::kStatic;
        }
        return objectColour(owner.name);
      case K::kObject: return objectColour(owner.name);
    }
    return palette::kStatic;
  }

  /// One colour per object, in the order objects come (compound children share their owner's).
  Rgb objectColour(std::string_view name) {
    if (name != last_object_) {
      last_object_ = std::string(name);
      ++objects_;
    }
    constexpr std::size_t n = std::size(palette::kObjects);
    return palette::kObjects[static_cast<std::size_t>(objects_ - 1) % n];
  }

  static constexpr CaptureOptions kTemplateOptions{};
  Scene& scene_;
  const CaptureOptions& options_;
  SceneTemplate* template_{nullptr};
  const sim::PoseSample* at_{nullptr};
  std::string last_object_;
  int objects_{0};
};

}  // namespace

Scene captureScene(const sim::WorldView& worlds, const CaptureOptions& options) {
  Scene scene;
  Collector c(scene, options);  // one collector: objects are coloured through all the worlds
  worlds.visitShapes(c);
  if (options.contacts) worlds.visitContacts(c);
  return scene;
}

SceneTemplate captureSceneTemplate(const sim::WorldView& worlds) {
  sim::PoseSample at;
  worlds.preparePoseSample(at, 0);
  worlds.samplePoses(at);
  SceneTemplate t;
  Collector c(t, at);
  worlds.visitShapes(c);
  return t;
}

Scene poseScene(const SceneTemplate& t, const sim::PoseSample& sample,
                const CaptureOptions& options) {
  Scene scene;
  scene.floor = t.scene.floor;
  scene.floor_z = t.scene.floor_z;
  scene.primitives.reserve(t.scene.primitives.size());
  for (std::size_t i = 0; i < t.scene.primitives.size(); ++i) {
    const auto o = static_cast<std::size_t>(t.object[i]);
    if (!sample.valid || o >= sample.X_WO.size()) {
      scene.primitives.push_back(t.scene.primitives[i]);
      continue;
    }
    if (sample.parked[o]) continue;
    Primitive p = t.scene.primitives[i];
    p.X_WP = sample.X_WO[o] * t.X_OP[i];
    scene.primitives.push_back(std::move(p));
  }
  if (!sample.valid || !options.contacts) return scene;
  for (std::size_t k = 0; k < sample.contact_count; ++k) {
    const sim::ContactPointInfo& c = sample.contacts[k];
    if (!drawn(c, options)) continue;
    scene.contacts.push_back({c.p_W, c.n_W, c.normal_force});
  }
  return scene;
}

}  // namespace hil::render
