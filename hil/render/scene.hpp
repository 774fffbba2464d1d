// What the renderer draws: a list of coloured primitives with their poses in the world frame W
// (z up), contact marks, and a floor. A Scene is a value, taken from the worlds by
// captureScene or written by hand (tests): it outlives the world, so a report keeps snapshots of
// a run and renders them after the run, off the simulation loop.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Geometry>

namespace hil::sim {
class WorldView;
struct PoseSample;
}  // namespace hil::sim

namespace hil::render {

struct Rgb {
  std::uint8_t r{0}, g{0}, b{0};
  friend bool operator==(Rgb, Rgb) = default;
};

/// One solid. Frame P is centred on it; cylinders and capsules run along P's `axis`.
struct Primitive {
  enum class Kind : std::uint8_t { kBox, kCylinder, kSphere, kCapsule, kMesh };
  Kind kind{Kind::kBox};
  Eigen::Isometry3d X_WP{Eigen::Isometry3d::Identity()};
  Eigen::Vector3d half_extents{Eigen::Vector3d::Zero()};  ///< box [m]
  double radius{0.0};                                     ///< cylinder, sphere, capsule [m]
  double half_length{0.0};  ///< cylinder: half its length; capsule: half its straight part [m]
  int axis{2};              ///< cylinder, capsule: 0 x, 1 y, 2 z
  /// kMesh: a convex hull as triangles (3 vertices each) in P; shared between snapshots.
  std::shared_ptr<const std::vector<Eigen::Vector3f>> triangles;
  Rgb colour{200, 200, 200};
};

/// A contact point and the normal force there (drawn as a dot and an arrow along the normal).
struct ContactMark {
  Eigen::Vector3d p_W{Eigen::Vector3d::Zero()};
  Eigen::Vector3d n_W{Eigen::Vector3d::UnitZ()};
  double force{0.0};  ///< [N]
};

struct Scene {
  std::vector<Primitive> primitives;
  std::vector<ContactMark> contacts;
  bool floor{true};     ///< a grey ground plane with a 0.5 m grid
  double floor_z{0.0};  ///< [m]
};

/// The colours captureScene gives (and tests rely on).
namespace palette {
inline constexpr Rgb kTable{158, 115, 71};         ///< a static body named "table"
inline constexpr Rgb kStatic{110, 130, 165};       ///< torso, seat, frame (the URDFs' frame blue)
inline constexpr Rgb kAvatarArm{232, 232, 236};    ///< avatar arm links (white, as a Panda)
inline constexpr Rgb kOperatorArm{196, 210, 232};  ///< operator arm links (blue-grey)
inline constexpr Rgb kHand{72, 72, 78};            ///< the body beyond an arm's F/T sensor
inline constexpr Rgb kFinger{48, 48, 54};          ///< finger sensing shapes (SimHand)
inline constexpr Rgb kContact{220, 30, 30};        ///< contact dots and force arrows
inline constexpr Rgb kFloor{206, 206, 200};
inline constexpr Rgb kGrid{180, 180, 174};
inline constexpr Rgb kBackground{235, 240, 246};
/// World-file objects other than the table, in the order the world lists them.
inline constexpr Rgb kObjects[] = {{200, 60, 50}, {50, 110, 200}, {230, 190, 40},
                                   {60, 170, 90}, {150, 80, 190}, {230, 130, 40}};
}  // namespace palette

struct CaptureOptions {
  bool contacts{true};            ///< take the contact points of the last step
  double min_contact_force{0.0};  ///< [N] drop points with less normal force
};

/// Every collision primitive of the worlds (both stations', or one sim::World) at its current
/// pose (sim::WorldView::visitShapes), with the palette's colours; parked objects are left out.
/// Not real-time (allocates).
[[nodiscard]] Scene captureScene(const sim::WorldView& worlds, const CaptureOptions& options = {});

/// A world's shapes captured once (before a real-time run), to be posed later from the
/// sim::PoseSample a world loop publishes: the report of a run whose world steps on another
/// thread never reads the world itself.
struct SceneTemplate {
  Scene scene;                          ///< every primitive, parked ones too, as captured
  std::vector<int> object;              ///< per primitive: its collision object (sample index)
  std::vector<Eigen::Isometry3d> X_OP;  ///< per primitive: its frame P in that object's frame O
};
/// Not real-time (allocates); reads the worlds, so call it while nothing steps them. The sample
/// must come from the same view (WorldView::samplePoses).
[[nodiscard]] SceneTemplate captureSceneTemplate(const sim::WorldView& worlds);
/// The template at the sample's poses, with its contacts: what captureScene would have given
/// at the instant of the sample. An invalid sample gives the template's poses, no contacts.
[[nodiscard]] Scene poseScene(const SceneTemplate& scene, const sim::PoseSample& sample,
                              const CaptureOptions& options = {});

}  // namespace hil::render
