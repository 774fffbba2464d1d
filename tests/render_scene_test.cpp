// The OSMesa renderer against pictures worked out by hand from the camera model of
// hil/render/camera.hpp (column = W/2 + F x/d, row = H/2 - F y/d, F = (H/2) / tan(fovy/2)) and
// the headlight of renderer.hpp (a face at angle theta to the view axis shows its colour times
// 0.35 + 0.65 cos theta); captureScene against the world file; PNG and base64 by their specs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "drivers/sim/world.hpp"
#include "hil/render/camera.hpp"
#include "hil/render/png.hpp"
#include "hil/render/renderer.hpp"
#include "hil/render/scene.hpp"
#include "hil/render/video.hpp"

namespace {

using hil::render::Camera;
using hil::render::Image;
using hil::render::Primitive;
using hil::render::Rgb;
using hil::render::Scene;
namespace palette = hil::render::palette;

const std::string kFixtures = std::string(HIL_SOURCE_DIR) + "/fixtures";

/// HIL_RENDER_TEST_DUMP=DIR writes each test's frame there, to look at.
void dump(const Image& im, const std::string& name) {
  if (const char* dir = std::getenv("HIL_RENDER_TEST_DUMP")) {
    hil::render::writePng(std::filesystem::path(dir) / (name + ".png"), im);
  }
}

bool near(Rgb a, Rgb b, int tolerance) {
  return std::abs(a.r - b.r) <= tolerance && std::abs(a.g - b.g) <= tolerance &&
         std::abs(a.b - b.b) <= tolerance;
}

std::string str(Rgb c) {
  return "(" + std::to_string(c.r) + ", " + std::to_string(c.g) + ", " + std::to_string(c.b) + ")";
}

Primitive box(Eigen::Vector3d centre, Eigen::Vector3d half, Rgb colour) {
  Primitive p;
  p.kind = Primitive::Kind::kBox;
  p.X_WP.translation() = centre;
  p.half_extents = half;
  p.colour = colour;
  return p;
}

/// Looking straight down from 2 m above a table top at z = 0.72, 90 deg vertical field of view,
/// 640x480: F = 240 px. Image up is +x (the up vector), image right is f x up = -y.
Camera topDown() {
  Camera c;
  c.eye = {0.0, 0.0, 2.72};
  c.target = {0.0, 0.0, 0.0};
  c.up = Eigen::Vector3d::UnitX();
  c.fovy_deg = 90.0;
  return c;
}

Scene tableScene() {
  Scene s;
  s.floor = false;
  // 1 m x 1 m top at z = 0.72.
  s.primitives.push_back(box({0, 0, 0.70}, {0.5, 0.5, 0.02}, palette::kTable));
  return s;
}

/// Bounding box (inclusive) of the pixels for which `inside` holds.
struct Bounds {
  int c0{100000}, c1{-1}, r0{100000}, r1{-1};
  int count{0};
};
template <typename F>
Bounds bounds(const Image& im, F inside) {
  Bounds b;
  for (int r = 0; r < im.height; ++r) {
    for (int c = 0; c < im.width; ++c) {
      if (!inside(im.at(c, r))) continue;
      b.c0 = std::min(b.c0, c);
      b.c1 = std::max(b.c1, c);
      b.r0 = std::min(b.r0, r);
      b.r1 = std::max(b.r1, r);
      ++b.count;
    }
  }
  return b;
}

TEST(RenderScene, TableTopSeenStraightOnHasItsOwnColourAndExtent) {
  hil::render::Renderer r(640, 480);
  const Image im = r.render(tableScene(), topDown());
  dump(im, "table");
  ASSERT_EQ(im.width, 640);
  ASSERT_EQ(im.height, 480);
  // Top face at depth 2.0: half-size 0.5 m -> 0.5 / 2.0 * 240 = 60 px around the centre, so
  // columns 260..379 and rows 180..299 (the side faces project inside it: 0.5 / 2.04 * 240).
  for (const auto& [c, r_] : {std::pair{320, 240}, {261, 181}, {378, 298}, {261, 298}}) {
    EXPECT_TRUE(near(im.at(c, r_), palette::kTable, 2))
        << c << "," << r_ << " " << str(im.at(c, r_));
  }
  const Bounds b = bounds(im, [](Rgb p) { return near(p, palette::kTable, 2); });
  EXPECT_EQ(b.c0, 260);
  EXPECT_EQ(b.c1, 379);
  EXPECT_EQ(b.r0, 180);
  EXPECT_EQ(b.r1, 299);
  EXPECT_EQ(b.count, 120 * 120);
  EXPECT_TRUE(near(im.at(5, 5), palette::kBackground, 1)) << str(im.at(5, 5));
  EXPECT_TRUE(near(im.at(258, 240), palette::kBackground, 1));
}

TEST(RenderScene, OffAxisBoxSilhouetteMatchesItsProjectedCorners) {
  Scene s = tableScene();
  const Rgb red{200, 60, 50};
  // 0.1 x 0.05 x 0.05 m box on the table: x in [0.15, 0.25], y in [-0.125, -0.075], z in
  // [0.72, 0.77]. Camera coordinates: image-up = x, image-right = -y, depth d = 2.72 - z.
  // Its corners: rows 240 - 240 x / d, columns 320 + 240 (-y) / d:
  //   top (d 1.95):    rows 209.23 .. 221.54, columns 329.23 .. 335.38
  //   bottom (d 2.00): rows 210.00 .. 222.00, columns 329.00 .. 335.00
  // Silhouette bounds: rows 209.23 .. 222.00 -> pixel centres 209.5 .. 221.5 (rows 209..221);
  // columns 329.00 .. 335.38 -> centres 329.5 .. 334.5 (columns 329..334).
  s.primitives.push_back(box({0.20, -0.10, 0.745}, {0.05, 0.025, 0.025}, red));
  hil::render::Renderer r(640, 480);
  const Image im = r.render(s, topDown());
  dump(im, "box");
  // Red in every shade the headlight gives it (the top face is exactly red; the sides darker).
  const Bounds b = bounds(im, [](Rgb p) { return p.r > p.g + 60 && p.r > p.b + 60; });
  EXPECT_NEAR(b.r0, 209, 1);
  EXPECT_NEAR(b.r1, 221, 1);
  EXPECT_NEAR(b.c0, 329, 1);
  EXPECT_NEAR(b.c1, 334, 1);
  // The top face (around row 215, column 332) has its normal along the view axis, and the
  // light is directional along that axis: cos 0 = 1, the colour itself.
  EXPECT_TRUE(near(im.at(332, 215), red, 2)) << str(im.at(332, 215));
}

TEST(RenderScene, SphereOnTheAxisProjectsToItsTangentCone) {
  Scene s = tableScene();
  Primitive ball;
  ball.kind = Primitive::Kind::kSphere;
  ball.radius = 0.1;
  ball.X_WP.translation() = Eigen::Vector3d(0, 0, 0.82);  // resting on the table top
  ball.colour = {0, 0, 255};
  s.primitives.push_back(ball);
  hil::render::Renderer r(640, 480);
  const Image im = r.render(s, topDown());
  dump(im, "sphere");
  // Centre at distance 1.9 on the axis: the tangent cone's half-angle has tan = R / sqrt(d^2 -
  // R^2) = 0.1 / 1.8974 -> radius 240 x 0.052705 = 12.649 px around (320, 240): pixel centres
  // 307.5 .. 332.5 along the middle row and column (26 px); area pi 12.649^2 = 502.7 px.
  const Bounds b = bounds(im, [](Rgb p) { return p.b > p.r + 40; });
  EXPECT_NEAR(b.c0, 307, 1);
  EXPECT_NEAR(b.c1, 332, 1);
  EXPECT_NEAR(b.r0, 307 - 80, 1);
  EXPECT_NEAR(b.r1, 332 - 80, 1);
  EXPECT_NEAR(b.count, 502.7, 502.7 * 0.04);
  // Its top point faces the camera: full colour there.
  EXPECT_TRUE(near(im.at(320, 240), Rgb{0, 0, 255}, 3)) << str(im.at(320, 240));
}

TEST(RenderScene, CylinderAndCapsuleAlongX) {
  Scene s;
  s.floor = false;
  Primitive cyl;
  cyl.kind = Primitive::Kind::kCylinder;
  cyl.axis = 0;  // along x: image up
  cyl.radius = 0.05;
  cyl.half_length = 0.2;
  cyl.X_WP.translation() = Eigen::Vector3d(0, 0.3, 0.72);
  cyl.colour = {0, 200, 0};
  Primitive cap = cyl;
  cap.kind = Primitive::Kind::kCapsule;
  cap.X_WP.translation() = Eigen::Vector3d(0, -0.3, 0.72);
  cap.colour = {200, 0, 200};
  s.primitives = {cyl, cap};
  hil::render::Renderer r(640, 480);
  const Image im = r.render(s, topDown());
  dump(im, "cylinder_capsule");
  // Cylinder: y = 0.3, so columns 320 + 240 k with k = -y / d. Its silhouette lines are the
  // planes -y - k d = 0 through the eye tangent to the circle of radius 0.05 around (y 0.3,
  // d 2.0): (0.3 + 2k)^2 = 0.05^2 (1 + k^2) -> k = (-1.2 -+ 0.202175) / 7.995 = -0.175381,
  // -0.124806 -> columns 277.91 .. 290.05 -> pixels 278..289. Along image up its end caps at
  // x = +-0.2 are nearest at their top (z 0.77, d 1.95): rows 240 -+ 240 x 0.2 / 1.95 =
  // 215.38 .. 264.62 -> rows 215..264.
  const Bounds bc = bounds(im, [](Rgb p) { return p.g > p.r + 40 && p.g > p.b + 40; });
  EXPECT_NEAR(bc.c0, 278, 1);
  EXPECT_NEAR(bc.c1, 289, 1);
  EXPECT_NEAR(bc.r0, 215, 1);
  EXPECT_NEAR(bc.r1, 264, 1);
  // Capsule: the same columns mirrored, 349.95 .. 362.09 -> pixels 350..361. Its spherical
  // ends (centres x = +-0.2, d 2.0) reach furthest along image up where the plane x - k d = 0
  // touches them: (0.2 - 2k)^2 = 0.05^2 (1 + k^2) -> k = (0.8 + 0.200935) / 7.995 = 0.125195
  // (the y offset does not enter) -> 30.05 px: rows 209.95 .. 270.05 -> rows 210..269.
  const Bounds bp = bounds(im, [](Rgb p) { return p.r > p.g + 40 && p.b > p.g + 40; });
  EXPECT_NEAR(bp.c0, 350, 1);
  EXPECT_NEAR(bp.c1, 361, 1);
  EXPECT_NEAR(bp.r0, 210, 1);
  EXPECT_NEAR(bp.r1, 269, 1);
}

TEST(RenderScene, ContactArrowPointsAlongTheNormal) {
  Scene s = tableScene();
  // 20 N along +x at the table centre: 20 x 0.004 = 0.08 m toward image up, the tip at row
  // 240 - 240 x 0.08 / 2.0 = 230.4. The head is a cone 0.03 m long of base radius 0.012 m
  // (1.44 px at d 2): it is wider than a pixel centre's 0.5 px off its axis (column 320.0) from
  // 0.5 / 1.44 x 0.03 = 0.0104 m (1.25 px) below the tip: the first lit row is 231 or 232.
  s.contacts.push_back({Eigen::Vector3d(0, 0, 0.72), Eigen::Vector3d::UnitX(), 20.0});
  hil::render::Renderer r(640, 480);
  const Image im = r.render(s, topDown());
  dump(im, "contact");
  const Bounds b = bounds(im, [](Rgb p) { return near(p, palette::kContact, 120) && p.g < 80; });
  ASSERT_GT(b.count, 0);
  EXPECT_GE(b.r0, 231);
  EXPECT_LE(b.r0, 232);
  // The dot (6 mm at d = 2 m: 0.72 px radius) and the head (12 mm: 1.44 px) are a few px wide.
  EXPECT_LE(b.c1 - b.c0, 4);
  // Without contacts drawn nothing red is there.
  hil::render::RenderOptions off;
  off.contacts = false;
  const Image clean = r.render(s, topDown(), off);
  EXPECT_EQ(bounds(clean, [](Rgb p) { return near(p, palette::kContact, 120) && p.g < 80; }).count,
            0);
}

TEST(RenderScene, CaptureSceneTakesTheWorldFileObjects) {
  const hil::sim::World world(hil::sim::loadWorldFile(kFixtures + "/worlds/bimanual.yaml"));
  const Scene s = hil::render::captureScene(world);
  // fixtures/worlds/bimanual.yaml: the table 0.8 x 1.2 x 0.04 m at (0.75, 0, 0.70); the cube
  // 0.05 m at (1.05, -0.30, 0.745); the can r 0.033, length 0.12 at (1.05, 0.30, 0.78); the
  // ball r 0.035 at (1.05, 0, 0.755).
  int tables = 0, cubes = 0, cans = 0, balls = 0, arm_parts = 0;
  for (const Primitive& p : s.primitives) {
    const Eigen::Vector3d x = p.X_WP.translation();
    if (p.colour == palette::kTable) {
      ++tables;
      EXPECT_EQ(p.kind, Primitive::Kind::kBox);
      EXPECT_TRUE(p.half_extents.isApprox(Eigen::Vector3d(0.4, 0.6, 0.02), 1e-9));
      EXPECT_TRUE(x.isApprox(Eigen::Vector3d(0.75, 0, 0.70), 1e-9));
    } else if (p.colour == palette::kObjects[0]) {
      ++cubes;
      EXPECT_EQ(p.kind, Primitive::Kind::kBox);
      EXPECT_TRUE(p.half_extents.isApprox(Eigen::Vector3d(0.025, 0.025, 0.025), 1e-9));
      EXPECT_NEAR((x - Eigen::Vector3d(1.05, -0.30, 0.745)).norm(), 0.0, 1e-3);
    } else if (p.colour == palette::kObjects[1]) {
      ++cans;
      EXPECT_EQ(p.kind, Primitive::Kind::kCylinder);
      EXPECT_EQ(p.axis, 2);
      EXPECT_NEAR(p.radius, 0.033, 1e-9);
      EXPECT_NEAR(p.half_length, 0.06, 1e-9);
    } else if (p.colour == palette::kObjects[2]) {
      ++balls;
      EXPECT_EQ(p.kind, Primitive::Kind::kSphere);
      EXPECT_NEAR(p.radius, 0.035, 1e-9);
    } else if (p.colour == palette::kAvatarArm || p.colour == palette::kOperatorArm) {
      ++arm_parts;
    }
  }
  EXPECT_EQ(tables, 1);
  EXPECT_EQ(cubes, 1);
  EXPECT_EQ(cans, 1);
  EXPECT_EQ(balls, 1);
  EXPECT_GT(arm_parts, 4 * 7);  // every moving link of the four arms has at least one shape
}

// A posed template must be what captureScene gives at the sample's instant: the second way of
// getting the same scene (visitShapes at the world's poses) is the reference, primitive by
// primitive. The world moves in between (the arms fall under gravity with no torque, the
// objects settle), a parked cube is left out and then spawned.
void expectSameScene(const Scene& posed, const Scene& direct) {
  ASSERT_EQ(posed.primitives.size(), direct.primitives.size());
  for (std::size_t i = 0; i < direct.primitives.size(); ++i) {
    const Primitive& a = posed.primitives[i];
    const Primitive& b = direct.primitives[i];
    EXPECT_EQ(a.kind, b.kind) << i;
    EXPECT_TRUE(a.colour == b.colour) << i;
    EXPECT_NEAR((a.X_WP.translation() - b.X_WP.translation()).norm(), 0.0, 1e-9) << i;
    EXPECT_NEAR((a.X_WP.linear() - b.X_WP.linear()).norm(), 0.0, 1e-9) << i;
    EXPECT_EQ(a.half_extents, b.half_extents) << i;
    EXPECT_EQ(a.radius, b.radius) << i;
  }
  ASSERT_EQ(posed.contacts.size(), direct.contacts.size());
  for (std::size_t k = 0; k < direct.contacts.size(); ++k) {
    EXPECT_EQ(posed.contacts[k].p_W, direct.contacts[k].p_W);
    EXPECT_EQ(posed.contacts[k].force, direct.contacts[k].force);
  }
}

TEST(RenderScene, APosedTemplateIsTheSceneCapturedAtTheSamplesInstant) {
  hil::sim::WorldDescription d = hil::sim::loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
  bool parked = false;
  for (hil::sim::ObjectDescription& o : d.objects) {
    if (o.name == "cube") parked = o.parked = true;
  }
  ASSERT_TRUE(parked);
  hil::sim::World world(d);
  const hil::render::SceneTemplate t = hil::render::captureSceneTemplate(world);
  hil::sim::PoseSample sample;
  world.preparePoseSample(sample);
  for (int k = 0; k < 300; ++k) world.step();
  world.samplePoses(sample);
  ASSERT_TRUE(sample.valid);
  const Scene before = hil::render::captureScene(world);
  expectSameScene(hil::render::poseScene(t, sample), before);
  // The template was taken at t = 0: its arm links must have moved since, or this proves little.
  double moved = 0.0;
  for (std::size_t i = 0; i < t.scene.primitives.size() && i < before.primitives.size(); ++i) {
    moved = std::max(
        moved, (t.scene.primitives[i].X_WP.translation() - before.primitives[i].X_WP.translation())
                   .norm());
  }
  EXPECT_GT(moved, 0.01);
  EXPECT_GT(t.scene.primitives.size(), before.primitives.size());  // the parked cube's box

  // Spawned: in both, at its spawn pose (0.05 m box resting on the table top at z 0.72).
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.translation() = Eigen::Vector3d(1.05, -0.30, 0.746);
  world.spawnObject(world.body("cube"), X_WB);
  for (int k = 0; k < 50; ++k) world.step();
  world.samplePoses(sample);
  const Scene after = hil::render::captureScene(world);
  EXPECT_EQ(after.primitives.size(), before.primitives.size() + 1);
  expectSameScene(hil::render::poseScene(t, sample), after);
}

// The same over both stations' worlds (a world per station): the template and the sample come
// from one WorldView, whose numbering runs through the operator's world, then the avatar's.
TEST(RenderScene, APosedTemplateOfTwoStationWorldsIsTheirSceneAtTheSamplesInstant) {
  const hil::sim::WorldDescription d = hil::sim::loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
  hil::sim::World op(hil::sim::stationWorld(d, hil::sim::Station::kOperator));
  hil::sim::World av(hil::sim::stationWorld(d, hil::sim::Station::kAvatar));
  const hil::sim::WorldView view(std::vector<const hil::sim::World*>{&op, &av});
  const hil::render::SceneTemplate t = hil::render::captureSceneTemplate(view);
  hil::sim::PoseSample sample;
  view.preparePoseSample(sample);
  for (int k = 0; k < 300; ++k) {
    op.step();
    av.step();
  }
  view.samplePoses(sample);
  ASSERT_TRUE(sample.valid);
  const Scene now = hil::render::captureScene(view);
  expectSameScene(hil::render::poseScene(t, sample), now);
  // Both stations are in it: the operator's arms and the avatar's, and the table.
  int operator_parts = 0, avatar_parts = 0, tables = 0;
  for (const Primitive& p : now.primitives) {
    operator_parts += p.colour == palette::kOperatorArm;
    avatar_parts += p.colour == palette::kAvatarArm;
    tables += p.colour == palette::kTable;
  }
  EXPECT_GT(operator_parts, 2 * 7);
  EXPECT_GT(avatar_parts, 2 * 7);
  EXPECT_EQ(tables, 1);
  EXPECT_FALSE(now.contacts.empty());  // the objects resting on the table, in the avatar's world
}

TEST(RenderScene, HeadCameraSeesTheTableMiddleAtTheImageCentre) {
  const hil::sim::World world(hil::sim::loadWorldFile(kFixtures + "/worlds/bimanual.yaml"));
  const Scene s = hil::render::captureScene(world);
  hil::render::Renderer r(640, 480);
  const Image im = r.render(s, hil::render::headCamera());
  dump(im, "head_camera");
  // The head camera looks from (0.12, 0, 1.45) at the table's middle (0.75, 0, 0.72): the view
  // axis f = (0.63, 0, -0.73) / 0.964262 = (0.653350, 0, -0.757055) meets the top (normal +z)
  // at cos = 0.757055, so the top shows the table colour x (0.35 + 0.65 x 0.757055) = x 0.842086:
  // (158, 115, 71) -> (133.05, 96.84, 59.79).
  const Rgb expected{133, 97, 60};
  EXPECT_TRUE(near(im.at(320, 240), expected, 2)) << str(im.at(320, 240));
  // The table's near top edge (0.35, 0, 0.72): p - eye = (0.23, 0, -0.73); image up u = s x f
  // = (0.757055, 0, 0.653350) with s = (0, -1, 0); y = -0.302823, depth 0.702921; F = 240 /
  // tan 30 deg = 415.692 -> row 240 + 415.692 x 0.302823 / 0.702921 = 419.08. Below it, down
  // to row 426.5 (the bottom edge, z = 0.68), the front face (normal -x, cos 0.653350: x 0.77468
  // -> (122, 89, 55)).
  EXPECT_TRUE(near(im.at(320, 416), expected, 2)) << str(im.at(320, 416));
  EXPECT_TRUE(near(im.at(320, 423), Rgb{122, 89, 55}, 2)) << str(im.at(320, 423));
}

TEST(RenderScene, ScriptedCameraInterpolates) {
  hil::render::CameraPath path;
  Camera a, b;
  a.eye = {0, 0, 1};
  b.eye = {2, 0, 1};
  a.fovy_deg = 40;
  b.fovy_deg = 60;
  path.keys = {{1.0, a}, {3.0, b}};
  EXPECT_DOUBLE_EQ(path.at(0.0).eye.x(), 0.0);
  EXPECT_DOUBLE_EQ(path.at(2.0).eye.x(), 1.0);
  EXPECT_DOUBLE_EQ(path.at(2.5).fovy_deg, 55.0);
  EXPECT_DOUBLE_EQ(path.at(9.0).eye.x(), 2.0);
}

TEST(RenderPng, RoundTripAndHeader) {
  Image im;
  im.width = 3;
  im.height = 2;
  im.rgb = {255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  const std::string png = hil::render::encodePng(im);
  // PNG signature, then the IHDR chunk: length 13, "IHDR", width 3, height 2 (big-endian),
  // bit depth 8, colour type 2 (truecolour).
  const std::string sig("\x89PNG\r\n\x1a\n", 8);
  ASSERT_GE(png.size(), 33U);
  EXPECT_EQ(png.substr(0, 8), sig);
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(png.substr(16, 8), std::string("\0\0\0\3\0\0\0\2", 8));
  EXPECT_EQ(png[24], 8);
  EXPECT_EQ(png[25], 2);
  const Image back = hil::render::decodePng(png);
  EXPECT_EQ(back.width, 3);
  EXPECT_EQ(back.height, 2);
  EXPECT_EQ(back.rgb, im.rgb);
  EXPECT_THROW((void)hil::render::decodePng(png.substr(0, 40)), hil::render::RenderError);
}

TEST(RenderPng, Base64RfcVectors) {
  // RFC 4648 section 10.
  EXPECT_EQ(hil::render::base64(""), "");
  EXPECT_EQ(hil::render::base64("f"), "Zg==");
  EXPECT_EQ(hil::render::base64("fo"), "Zm8=");
  EXPECT_EQ(hil::render::base64("foo"), "Zm9v");
  EXPECT_EQ(hil::render::base64("foob"), "Zm9vYg==");
  EXPECT_EQ(hil::render::base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(hil::render::base64("foobar"), "Zm9vYmFy");
}

/// A stand-in ffmpeg on the PATH: records its arguments and counts the bytes it is sent, so the
/// streaming contract is checked without ffmpeg installed.
TEST(RenderVideo, StreamsRawFramesToFfmpeg) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil_video_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "ffmpeg");
    f << "#!/bin/sh\n"
         "out=\"\"; for a in \"$@\"; do out=\"$a\"; done\n"  // the last argument: the output
         "echo \"$@\" > \"$out.args\"\n"
         "wc -c | tr -d ' ' > \"$out\"\n";
  }
  std::filesystem::permissions(dir / "ffmpeg", std::filesystem::perms::owner_all);
  const std::string old_path = std::getenv("PATH") ? std::getenv("PATH") : "";
  ::setenv("PATH", (dir.string() + ":" + old_path).c_str(), 1);
  ASSERT_TRUE(hil::render::findFfmpeg().has_value());
  {
    hil::render::VideoWriter w(dir / "out.mp4", 4, 2, 10.0);
    Image frame;
    frame.width = 4;
    frame.height = 2;
    frame.rgb.assign(4 * 2 * 3, 7);
    for (int i = 0; i < 5; ++i) EXPECT_TRUE(w.addFrame(frame));
    EXPECT_TRUE(w.close()) << w.error();
    EXPECT_EQ(w.frames(), 5);
  }
  ::setenv("PATH", old_path.c_str(), 1);
  std::ifstream count(dir / "out.mp4");
  long bytes = 0;
  count >> bytes;
  EXPECT_EQ(bytes, 5 * 4 * 2 * 3);
  std::ifstream args_file(dir / "out.mp4.args");
  std::string args((std::istreambuf_iterator<char>(args_file)), {});
  EXPECT_NE(args.find("-f rawvideo -pix_fmt rgb24 -s 4x2"), std::string::npos) << args;
  EXPECT_NE(args.find("-pix_fmt yuv420p"), std::string::npos) << args;
  std::filesystem::remove_all(dir);
}

}  // namespace
