// A pinhole camera, as gluLookAt + gluPerspective define it, so that where a point lands in the
// image can be worked out by hand:
//
//   forward f = (target - eye) / |target - eye|, right s = f x up / |f x up|, image up u = s x f.
//   A point p has camera coordinates x = s.(p - eye), y = u.(p - eye), d = f.(p - eye) (depth).
//   F = (height / 2) / tan(fovy / 2) is the focal length in pixels, the same horizontally (square
//   pixels), and the point lands at
//     column = width / 2 + F x / d,   row = height / 2 - F y / d
//   with (0, 0) the top-left corner of the top-left pixel; pixel (i, j) covers [i, i+1) x [j, j+1)
//   and is lit if its centre (i + 0.5, j + 0.5) is inside a primitive's projection.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

namespace hil::render {

struct Camera {
  Eigen::Vector3d eye{2.0, 0.0, 1.5};
  Eigen::Vector3d target{0.0, 0.0, 0.8};
  Eigen::Vector3d up{Eigen::Vector3d::UnitZ()};
  double fovy_deg{50.0};  ///< vertical field of view [deg]
  double near_m{0.02};    ///< clipping planes [m]
  double far_m{40.0};
};

/// A named view of the bimanual world (fixtures/worlds/bimanual.yaml: the avatar at the world
/// origin facing +x with the table at x = 0.35..1.15 m, top z = 0.72 m; the operator station
/// 3 m behind, at x = -3 m).
struct NamedCamera {
  std::string name;
  std::string title;
  Camera camera;
};

/// The avatar's head camera: eye at (0.12, 0, 1.45) m in the avatar station frame (here W), looking
/// forward and down at the middle of the table (0.75, 0, 0.72), 60 deg vertical field of view.
/// The eye is at the front of the head: the torso's upper box reaches x = 0.11 m with its top at
/// z = 1.386 m, so an eye further back (x = 0.05) sees mostly its own chest below the image centre.
[[nodiscard]] Camera headCamera();
/// Both avatar arms and the table from the front-left, above the table's far corner.
[[nodiscard]] Camera overviewCamera();
/// The operator station (x = -3 m) from the front-right.
[[nodiscard]] Camera operatorCamera();

/// "head", "overview", "operator"; the report renders these.
[[nodiscard]] std::vector<NamedCamera> standardCameras();

/// A camera scripted over time: keyframes (t [s], camera) interpolated linearly in eye, target
/// and field of view (clamped outside the keyframes). Empty: the default Camera.
struct CameraPath {
  std::vector<std::pair<double, Camera>> keys;
  [[nodiscard]] Camera at(double t) const;
};

}  // namespace hil::render
