// The scene of a run in a recording, as Foxglove's 3D panel reads it: the poses of the links and
// objects as `foxglove.FrameTransforms`, their shapes and the contacts as `foxglove.SceneUpdate`,
// JSON-encoded (message encoding "json") and described by JSON Schemas (schema encoding
// "jsonschema") with Foxglove's schema names, so the panel recognises them (hil/record/README.md,
// "The scene").
//
// Channels (all four added by the constructor):
//   /scene/transforms         foxglove.FrameTransforms  every moving frame, at the scene rate
//   /scene/transforms_static  foxglove.FrameTransforms  every static frame, at t = 0 and again
//                                                        every second (repeatStatic)
//   /scene/bodies             foxglove.SceneUpdate      one entity per frame with its shapes,
//                                                        frame-locked, as the static frames
//   /scene/contacts           foxglove.SceneUpdate      one entity "contacts" in "world": a dot
//                                                        and a force arrow per contact point, at
//                                                        the scene rate (replaces the last one)
// Every frame's parent is "world" (the world frame W of the simulation, z up): each transform is
// the simulated pose as it is, not a composition that would pile up rounding.
//
// Real-time: recordTransforms and recordContacts format into buffers sized in the constructor
// (std::to_chars, 9 significant digits: 1 nm on a metre, 1e-9 on a quaternion) and do not
// allocate; they return false (error()) instead of throwing. The once-only messages
// (writeStatic) allocate and are written before the loop starts.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hil/record/mcap_writer.hpp"

namespace hil::record {

/// A pose: position [m] and unit quaternion (x, y, z, w).
struct ScenePose {
  std::array<double, 3> p{0.0, 0.0, 0.0};
  std::array<double, 4> q{0.0, 0.0, 0.0, 1.0};
};

struct SceneColor {
  double r{0.8}, g{0.8}, b{0.8}, a{1.0};  ///< 0..1
};

/// One shape of an entity, in its frame. Foxglove's cylinders run along their z.
struct SceneShape {
  enum class Kind : std::uint8_t { kCube, kSphere, kCylinder, kTriangles };
  Kind kind{Kind::kCube};
  ScenePose pose;                             ///< the shape's centre in the entity's frame
  std::array<double, 3> size{0.0, 0.0, 0.0};  ///< full extents [m]; sphere, cylinder: diameters
  std::vector<std::array<double, 3>> points;  ///< kTriangles: 3 per triangle, in the shape's pose
  SceneColor color;
};

/// An entity of /scene/bodies: the shapes of one frame.
struct SceneEntityShapes {
  std::string frame;  ///< its frame (and the entity's id)
  std::vector<SceneShape> shapes;
  std::vector<std::pair<std::string, std::string>> metadata;  ///< e.g. {"kind", "arm link"}
};

/// A contact point of the last step: where, the normal on the second body, and the normal force.
struct SceneContact {
  std::array<double, 3> p_W{0.0, 0.0, 0.0};  ///< [m]
  std::array<double, 3> n_W{0.0, 0.0, 1.0};  ///< unit
  double force{0.0};                         ///< [N]
};

class SceneRecorder {
 public:
  inline static constexpr std::string_view kWorldFrame = "world";
  /// Arrow length per newton of normal force [m/N], and the longest arrow drawn [m].
  inline static constexpr double kArrowPerNewton = 0.005;
  inline static constexpr double kArrowMax = 0.3;

  /// Not real-time. Adds the scene's schemas and channels to `writer` (which must outlive this).
  /// `moving_frames`: the frames recordTransforms poses, in that order. `max_contacts`: the
  /// most contacts one recordContacts takes.
  /// @throws std::invalid_argument for an empty frame name or one with a character outside
  ///         [A-Za-z0-9_/.#-]; as McapWriter::addSchema / addChannel.
  SceneRecorder(McapWriter& writer, std::vector<std::string> moving_frames,
                std::size_t max_contacts);

  /// Not real-time. Writes the static frames and the shapes, stamped `t_ns` (the run's start).
  /// @throws std::invalid_argument for a bad frame name; false (error()) if the writer failed.
  [[nodiscard]] bool writeStatic(std::int64_t t_ns,
                                 const std::vector<std::pair<std::string, ScenePose>>& frames,
                                 const std::vector<SceneEntityShapes>& entities);

  /// Real-time. Writes writeStatic's two messages again, logged at `t_ns` (their contents keep
  /// t = 0): a viewer that opens or seeks the file past the start finds the static frames and
  /// the shapes in the last second without depending on how it backfills. No-op before
  /// writeStatic.
  [[nodiscard]] bool repeatStatic(std::int64_t t_ns) noexcept;

  /// Real-time. One FrameTransforms of every moving frame (`poses` in the constructor's order).
  [[nodiscard]] bool recordTransforms(std::int64_t t_ns, std::span<const ScenePose> poses) noexcept;
  /// Real-time. One SceneUpdate with these contacts (at most max_contacts; more are left out).
  [[nodiscard]] bool recordContacts(std::int64_t t_ns,
                                    std::span<const SceneContact> contacts) noexcept;

  [[nodiscard]] std::string error() const;
  [[nodiscard]] std::size_t movingFrameCount() const noexcept { return frames_.size(); }

  /// The JSON Schema documents written for the two message types: the fields of Foxglove's
  /// published foxglove.FrameTransforms and foxglove.SceneUpdate that hil writes, with their
  /// types (Foxglove's schemas require no field; neither do these).
  [[nodiscard]] static std::string frameTransformsSchema();
  [[nodiscard]] static std::string sceneUpdateSchema();

  /// The JSON text of one FrameTransforms / contacts SceneUpdate (tests, tools). Not real-time.
  [[nodiscard]] static std::string formatTransforms(std::int64_t t_ns,
                                                    const std::vector<std::string>& frames,
                                                    std::span<const ScenePose> poses);

 private:
  McapWriter& writer_;
  std::uint16_t transforms_{0}, static_transforms_{0}, bodies_{0}, contacts_{0};
  std::vector<std::string> frames_;  // the moving frames' preformatted middle parts
  std::size_t max_contacts_;
  std::vector<char> buffer_;                          // one message
  std::string static_transforms_text_, bodies_text_;  // writeStatic's messages
  std::string_view reject_;                           // first rejected call (a literal)
};

}  // namespace hil::record
