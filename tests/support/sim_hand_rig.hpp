// A world for the simulated hands and gloves: the avatar robot alone (fixtures/urdf/avatar.urdf,
// assembly "avatar": torso, two braked Pandas with F/T sensors and hand frames), plus whatever
// objects a test adds, placed in a hand's frame. Shared by the sim_hand* and sim_glove* tests.
#pragma once

#include <string>
#include <vector>

#include "drivers/sim/world.hpp"

namespace hil::test {

inline sim::WorldDescription avatarOnlyWorld(std::vector<sim::ObjectDescription> objects = {}) {
  sim::WorldDescription d;
  sim::AssemblyDescription a;
  a.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/avatar.urdf";
  a.name = "avatar";
  d.assemblies.push_back(a);
  d.objects = std::move(objects);
  return d;
}

/// X_WH of the avatar's `<prefix>hand_frame` in the avatar-only world (arms at the ready pose).
inline sim::Isometry3d avatarHandFrame(const std::string& prefix) {
  sim::World w(avatarOnlyWorld());
  return w.pose(w.body("avatar/" + prefix + "hand_frame"));
}

/// A static box [m] with its centre at c_H and full extents `size_H` along the hand frame's
/// axes.
inline sim::ObjectDescription boxInHandFrame(const std::string& name, const sim::Isometry3d& X_WH,
                                             const sim::Vector3d& c_H, const sim::Vector3d& size_H,
                                             double mass = 0.0) {
  sim::ObjectDescription o;
  o.name = name;
  o.shape = sim::ShapeKind::kBox;
  o.size = size_H;
  o.mass = mass;
  o.X_WB = X_WH;
  o.X_WB.translation() = X_WH * c_H;
  return o;
}

}  // namespace hil::test
