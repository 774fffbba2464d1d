#include "hil/render/scene.hpp"

#include <string>
#include <string_view>

#include "drivers/sim/world.hpp"

namespace hil::render {

namespace {

class Collector final : public sim::ShapeVisitor, public sim::ContactVisitor {
 public:
  Collector(Scene& scene, const CaptureOptions& options) : scene_(scene), options_(options) {}

  void shape(const sim::ShapeOwner& owner, const sim::ShapePrimitive& s) override {
    if (owner.parked) return;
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
    p.colour = colourOf(owner);
    scene_.primitives.push_back(std::move(p));
  }

  void contact(const sim::ContactPointInfo& c) override {
    if (c.sensing || c.normal_force < options_.min_contact_force) return;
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

  Scene& scene_;
  const CaptureOptions& options_;
  std::string last_object_;
  int objects_{0};
};

}  // namespace

Scene captureScene(const sim::World& world, const CaptureOptions& options) {
  Scene scene;
  Collector c(scene, options);
  world.visitShapes(c);
  if (options.contacts) world.visitContacts(c);
  return scene;
}

}  // namespace hil::render
