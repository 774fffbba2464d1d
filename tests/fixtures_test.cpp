// Checks of the URDF fixtures in fixtures/urdf against numbers typed by hand from the Panda
// tables (shared reference libfranka.md, section 5), the avatar layout from the paper, and the
// frame conventions in fixtures/README.md. Every expectation here is worked out independently
// of the generator (fixtures/tools/make_urdf.py); the last test only checks that the committed
// files are what the generator writes.
#include <gtest/gtest.h>
#include <unistd.h>
#include <urdf_parser/urdf_parser.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

constexpr double kPi = std::numbers::pi;

fs::path fixture_dir() { return fs::path(HIL_SOURCE_DIR) / "fixtures" / "urdf"; }

const std::vector<std::string> kFixtureFiles = {"panda.urdf",
                                                "panda_ft_hand.urdf",
                                                "avatar.urdf",
                                                "operator_initial.urdf",
                                                "operator_optimized.urdf",
                                                "svh.urdf",
                                                "sih.urdf"};

urdf::ModelInterfaceSharedPtr load(const std::string& file) {
  auto model = urdf::parseURDFFile((fixture_dir() / file).string());
  if (!model) {
    ADD_FAILURE() << "cannot parse " << file;
  }
  return model;
}

// ---- A minimal rigid transform, written out so the test does not trust any library's
// composition conventions. URDF rpy means R = Rz(yaw) * Ry(pitch) * Rx(roll).

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<Vec3, 3>;  // row-major

struct Transform {
  Mat3 rotation{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  Vec3 translation{0, 0, 0};  // [m]
};

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 out{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      out[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
    }
  }
  return out;
}

Vec3 apply(const Mat3& a, const Vec3& v) {
  return {a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
          a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
          a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2]};
}

Transform compose(const Transform& parent_from_mid, const Transform& mid_from_child) {
  Transform out;
  out.rotation = multiply(parent_from_mid.rotation, mid_from_child.rotation);
  const Vec3 moved = apply(parent_from_mid.rotation, mid_from_child.translation);
  for (int i = 0; i < 3; ++i) {
    out.translation[i] = parent_from_mid.translation[i] + moved[i];
  }
  return out;
}

Mat3 rotation_from_rpy(double roll, double pitch, double yaw) {
  const double cr = std::cos(roll), sr = std::sin(roll);
  const double cp = std::cos(pitch), sp = std::sin(pitch);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const Mat3 rx{{{1, 0, 0}, {0, cr, -sr}, {0, sr, cr}}};
  const Mat3 ry{{{cp, 0, sp}, {0, 1, 0}, {-sp, 0, cp}}};
  const Mat3 rz{{{cy, -sy, 0}, {sy, cy, 0}, {0, 0, 1}}};
  return multiply(rz, multiply(ry, rx));
}

Transform from_urdf(const urdf::Pose& pose) {
  double roll = 0.0;
  double pitch = 0.0;
  double yaw = 0.0;
  pose.rotation.getRPY(roll, pitch, yaw);
  Transform out;
  out.rotation = rotation_from_rpy(roll, pitch, yaw);
  out.translation = {pose.position.x, pose.position.y, pose.position.z};
  return out;
}

// Pose of `link` in `root` with every joint at zero, by composing the URDF joint origins.
Transform pose_at_zero(const urdf::ModelInterface& model, const std::string& root,
                       const std::string& link) {
  std::vector<Transform> chain;  // tip first
  std::string name = link;
  while (name != root) {
    const auto found = model.getLink(name);
    if (!found || !found->parent_joint) {
      ADD_FAILURE() << link << " does not hang below " << root;
      return {};
    }
    chain.push_back(from_urdf(found->parent_joint->parent_to_joint_origin_transform));
    name = found->parent_joint->parent_link_name;
  }
  Transform root_from_link;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    root_from_link = compose(root_from_link, *it);
  }
  return root_from_link;
}

Vec3 column(const Mat3& m, int c) { return {m[0][c], m[1][c], m[2][c]}; }

void expect_vec_near(const Vec3& actual, const Vec3& expected, double tolerance,
                     const std::string& what) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(actual[i], expected[i], tolerance) << what << " component " << i;
  }
}

double distance(const Vec3& a, const Vec3& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// ---- Panda numbers typed from libfranka.md section 5.

struct JointLimit {
  double lower;     // [rad]
  double upper;     // [rad]
  double velocity;  // [rad/s]
  double effort;    // [N*m]
};

constexpr std::array<JointLimit, 7> kPandaLimits{{
    {-2.8973, 2.8973, 2.175, 87.0},
    {-1.7628, 1.7628, 2.175, 87.0},
    {-2.8973, 2.8973, 2.175, 87.0},
    {-3.0718, -0.0698, 2.175, 87.0},
    {-2.8973, 2.8973, 2.61, 12.0},
    {-0.0175, 3.7525, 2.61, 12.0},
    {-2.8973, 2.8973, 2.61, 12.0},
}};

// Link masses [kg], links 0..7 (inertial table).
constexpr std::array<double, 8> kPandaLinkMass{0.629769, 4.970684, 0.646926, 3.228604,
                                               3.587895, 1.225946, 1.666555, 0.735522};

// Joint origins in the parent link, worked out by hand from the Craig DH rows
// (a, d, alpha): xyz = (a, -sin(alpha) d, cos(alpha) d), rpy = (alpha, 0, 0).
struct Origin {
  Vec3 xyz;     // [m]
  double roll;  // [rad]
};
const std::array<Origin, 8> kPandaOrigins{{
    {{0, 0, 0.333}, 0},
    {{0, 0, 0}, -kPi / 2},
    {{0, -0.316, 0}, kPi / 2},
    {{0.0825, 0, 0}, kPi / 2},
    {{-0.0825, 0.384, 0}, -kPi / 2},
    {{0, 0, 0}, kPi / 2},
    {{0.088, 0, 0}, kPi / 2},
    {{0, 0, 0.107}, 0},  // the flange
}};

std::string panda_link(const std::string& prefix, int i) {
  return prefix + "panda_link" + std::to_string(i);
}

TEST(Fixtures, EveryFixtureParsesWithTheExpectedRoot) {
  const std::vector<std::string> roots = {"panda_link0", "panda_link0", "world",     "world",
                                          "world",       "hand_frame",  "hand_frame"};
  for (std::size_t i = 0; i < kFixtureFiles.size(); ++i) {
    const auto model = load(kFixtureFiles[i]);
    ASSERT_TRUE(model) << kFixtureFiles[i];
    EXPECT_EQ(model->getRoot()->name, roots[i]) << kFixtureFiles[i];
  }
}

TEST(Fixtures, PandaHasSevenRevoluteJointsWithTheTableLimits) {
  const auto model = load("panda.urdf");
  ASSERT_TRUE(model);
  int revolute = 0;
  for (const auto& [name, joint] : model->joints_) {
    if (joint->type == urdf::Joint::REVOLUTE) {
      ++revolute;
    } else {
      EXPECT_EQ(joint->type, urdf::Joint::FIXED) << name;
    }
  }
  EXPECT_EQ(revolute, 7);

  for (int i = 1; i <= 7; ++i) {
    const std::string name = "panda_joint" + std::to_string(i);
    const auto joint = model->getJoint(name);
    ASSERT_TRUE(joint) << name;
    EXPECT_EQ(joint->type, urdf::Joint::REVOLUTE) << name;
    EXPECT_EQ(joint->parent_link_name, panda_link("", i - 1));
    EXPECT_EQ(joint->child_link_name, panda_link("", i));
    EXPECT_EQ(joint->axis.x, 0.0) << name;
    EXPECT_EQ(joint->axis.y, 0.0) << name;
    EXPECT_EQ(joint->axis.z, 1.0) << name;
    ASSERT_TRUE(joint->limits) << name;
    const JointLimit& expected = kPandaLimits[static_cast<std::size_t>(i - 1)];
    EXPECT_DOUBLE_EQ(joint->limits->lower, expected.lower) << name;
    EXPECT_DOUBLE_EQ(joint->limits->upper, expected.upper) << name;
    EXPECT_DOUBLE_EQ(joint->limits->velocity, expected.velocity) << name;
    EXPECT_DOUBLE_EQ(joint->limits->effort, expected.effort) << name;
    ASSERT_TRUE(joint->dynamics) << name;
    EXPECT_DOUBLE_EQ(joint->dynamics->damping, 0.003) << name;
    EXPECT_DOUBLE_EQ(joint->dynamics->friction, 0.0) << name;
  }
  const auto flange = model->getJoint("panda_joint8");
  ASSERT_TRUE(flange);
  EXPECT_EQ(flange->type, urdf::Joint::FIXED);
  EXPECT_EQ(flange->child_link_name, "panda_link8");
}

TEST(Fixtures, PandaJointOriginsFollowTheDhTable) {
  const auto model = load("panda.urdf");
  ASSERT_TRUE(model);
  for (int i = 1; i <= 8; ++i) {
    const std::string name = "panda_joint" + std::to_string(i);
    const auto joint = model->getJoint(name);
    ASSERT_TRUE(joint) << name;
    const Transform actual = from_urdf(joint->parent_to_joint_origin_transform);
    const Origin& expected = kPandaOrigins[static_cast<std::size_t>(i - 1)];
    expect_vec_near(actual.translation, expected.xyz, 1e-9, name + " xyz");
    const Mat3 expected_rotation = rotation_from_rpy(expected.roll, 0, 0);
    for (int c = 0; c < 3; ++c) {
      expect_vec_near(column(actual.rotation, c), column(expected_rotation, c), 1e-9,
                      name + " rotation column " + std::to_string(c));
    }
  }
}

TEST(Fixtures, PandaFlangeAtZeroConfigurationIsWhereTheDhTableSaysItIs) {
  // At q = 0 the Panda stands upright with the flange pointing down: x = a4 + a5 + a7 =
  // 0.0825 - 0.0825 + 0.088 m, z = d1 + d3 + d5 - d_flange = 0.333 + 0.316 + 0.384 - 0.107 m.
  const auto model = load("panda.urdf");
  ASSERT_TRUE(model);
  const Transform base_from_flange = pose_at_zero(*model, "panda_link0", "panda_link8");
  expect_vec_near(base_from_flange.translation, {0.088, 0.0, 0.926}, 1e-9, "flange position");
  expect_vec_near(column(base_from_flange.rotation, 2), {0, 0, -1}, 1e-9, "flange z");
  expect_vec_near(column(base_from_flange.rotation, 0), {1, 0, 0}, 1e-9, "flange x");
}

TEST(Fixtures, PandaMassesMatchTheInertialTable) {
  const auto model = load("panda.urdf");
  ASSERT_TRUE(model);
  double total_mass = 0.0;  // [kg]
  for (int i = 0; i <= 7; ++i) {
    const auto link = model->getLink(panda_link("", i));
    ASSERT_TRUE(link) << i;
    ASSERT_TRUE(link->inertial) << i;
    EXPECT_DOUBLE_EQ(link->inertial->mass, kPandaLinkMass[static_cast<std::size_t>(i)]) << i;
    total_mass += link->inertial->mass;
  }
  EXPECT_NEAR(total_mass, 16.69, 0.01);
  const auto flange = model->getLink("panda_link8");
  ASSERT_TRUE(flange);
  EXPECT_FALSE(flange->inertial) << "the flange is a massless frame";

  // One full row of the table, to catch a swapped inertia order (table: xx yy zz xy xz yz).
  const auto link4 = model->getLink("panda_link4")->inertial;
  EXPECT_DOUBLE_EQ(link4->origin.position.x, -0.05317);
  EXPECT_DOUBLE_EQ(link4->origin.position.y, 0.104419);
  EXPECT_DOUBLE_EQ(link4->origin.position.z, 0.027454);
  EXPECT_DOUBLE_EQ(link4->ixx, 0.025853);
  EXPECT_DOUBLE_EQ(link4->iyy, 0.019552);
  EXPECT_DOUBLE_EQ(link4->izz, 0.028323);
  EXPECT_DOUBLE_EQ(link4->ixy, 0.007796);
  EXPECT_DOUBLE_EQ(link4->ixz, -0.001332);
  EXPECT_DOUBLE_EQ(link4->iyz, 0.008641);
}

TEST(Fixtures, EveryPandaLinkHasCollisionGeometry) {
  const auto model = load("panda.urdf");
  ASSERT_TRUE(model);
  for (int i = 0; i <= 7; ++i) {
    const auto link = model->getLink(panda_link("", i));
    ASSERT_TRUE(link);
    EXPECT_FALSE(link->collision_array.empty()) << i;
  }
}

TEST(Fixtures, SingleArmSensorAndHandFrames) {
  const auto model = load("panda_ft_hand.urdf");
  ASSERT_TRUE(model);
  const auto sensor = model->getLink("ft_sensor_link");
  ASSERT_TRUE(sensor);
  ASSERT_TRUE(sensor->inertial);
  EXPECT_DOUBLE_EQ(sensor->inertial->mass, 0.347);  // HEX-E datasheet
  const auto hand = model->getLink("hand_base");
  ASSERT_TRUE(hand);
  ASSERT_TRUE(hand->inertial);
  EXPECT_DOUBLE_EQ(hand->inertial->mass, 1.0);
  for (const char* frame : {"ft_sensor_frame", "hand_frame"}) {
    const auto link = model->getLink(frame);
    ASSERT_TRUE(link) << frame;
    EXPECT_FALSE(link->inertial) << frame << " is a massless frame";
  }

  // The measurement frame: on the sensor's tool-side face, 50 mm out along the flange z,
  // axes parallel to the flange.
  const Transform flange_from_ft = pose_at_zero(*model, "panda_link8", "ft_sensor_frame");
  expect_vec_near(flange_from_ft.translation, {0, 0, 0.050}, 1e-9, "F/T frame position");
  expect_vec_near(column(flange_from_ft.rotation, 2), {0, 0, 1}, 1e-9, "F/T frame z");
  expect_vec_near(column(flange_from_ft.rotation, 0), {1, 0, 0}, 1e-9, "F/T frame x");

  // Robot-hand convention (README): fingers point away from the wrist (hand x = flange z), the
  // palm faces the flange's -x (hand z = -flange x), so hand y = flange y.
  const Transform flange_from_hand = pose_at_zero(*model, "panda_link8", "hand_frame");
  expect_vec_near(column(flange_from_hand.rotation, 0), {0, 0, 1}, 1e-9, "hand x");
  expect_vec_near(column(flange_from_hand.rotation, 2), {-1, 0, 0}, 1e-9, "hand z");
  expect_vec_near(column(flange_from_hand.rotation, 1), {0, 1, 0}, 1e-9, "hand y");
  EXPECT_GT(flange_from_hand.translation[2], 0.05) << "palm beyond the sensor";
}

void expect_two_arm_links(const urdf::ModelInterface& model, const std::string& file) {
  for (const std::string side : {"right_", "left_"}) {
    for (int i = 0; i <= 8; ++i) {
      EXPECT_TRUE(model.getLink(panda_link(side, i))) << file << " " << panda_link(side, i);
    }
    for (int i = 1; i <= 7; ++i) {
      const auto joint = model.getJoint(side + "panda_joint" + std::to_string(i));
      ASSERT_TRUE(joint) << file;
      EXPECT_EQ(joint->type, urdf::Joint::REVOLUTE);
    }
    for (const char* name : {"ft_sensor_link", "ft_sensor_frame", "hand_base", "hand_frame"}) {
      EXPECT_TRUE(model.getLink(side + name)) << file << " " << side << name;
    }
    EXPECT_FALSE(model.getLink(side + "hand_frame")->inertial) << file;
    EXPECT_FALSE(model.getLink(side + "ft_sensor_frame")->inertial) << file;
  }
}

TEST(Fixtures, AvatarShouldersAreAtTheirPaperHeightAndWidth) {
  const auto model = load("avatar.urdf");
  ASSERT_TRUE(model);
  expect_two_arm_links(*model, "avatar.urdf");
  EXPECT_TRUE(model->getLink("torso"));

  // The joint-2 point is the origin of panda_link2 (joint 2's origin has no offset), reached
  // from the world by composing the joint origins at q = 0.
  const Vec3 right_shoulder = pose_at_zero(*model, "world", "right_panda_link2").translation;
  const Vec3 left_shoulder = pose_at_zero(*model, "world", "left_panda_link2").translation;
  EXPECT_NEAR(right_shoulder[2], 1.10, 0.005);
  EXPECT_NEAR(left_shoulder[2], 1.10, 0.005);
  EXPECT_LT(distance(right_shoulder, left_shoulder), 0.9);
  EXPECT_LT(right_shoulder[1], 0.0) << "right arm on the robot's right (-y)";
  EXPECT_GT(left_shoulder[1], 0.0);

  // Bases on the torso sides, z pointing outward.
  const Mat3 right_base = pose_at_zero(*model, "world", "right_panda_link0").rotation;
  const Mat3 left_base = pose_at_zero(*model, "world", "left_panda_link0").rotation;
  EXPECT_LT(right_base[1][2], -0.5) << "right base z points to the right";
  EXPECT_GT(left_base[1][2], 0.5) << "left base z points to the left";

  // Hands: SVH stand-in right (datasheet 1.3 kg), SIH stand-in left (estimate 0.8 kg).
  EXPECT_DOUBLE_EQ(model->getLink("right_hand_base")->inertial->mass, 1.3);
  EXPECT_DOUBLE_EQ(model->getLink("left_hand_base")->inertial->mass, 0.8);
  EXPECT_DOUBLE_EQ(model->getLink("right_ft_sensor_link")->inertial->mass, 0.347);
  EXPECT_DOUBLE_EQ(model->getLink("left_ft_sensor_link")->inertial->mass, 0.347);
}

TEST(Fixtures, OperatorStationsHaveSeatGlovesAndHandFrames) {
  for (const std::string file : {"operator_initial.urdf", "operator_optimized.urdf"}) {
    const auto model = load(file);
    ASSERT_TRUE(model) << file;
    expect_two_arm_links(*model, file);
    ASSERT_TRUE(model->getLink("seat")) << file;
    for (const std::string side : {"right_", "left_"}) {
      EXPECT_DOUBLE_EQ(model->getLink(side + "hand_base")->inertial->mass, 0.3) << file;
      // Glove convention (README): the sensor sits on the back of the hand, so the palm
      // normal (hand z) is the flange z, and the palm is beyond the sensor face.
      const Transform flange_from_hand =
          pose_at_zero(*model, side + "panda_link8", side + "hand_frame");
      expect_vec_near(column(flange_from_hand.rotation, 2), {0, 0, 1}, 1e-9,
                      file + " " + side + "hand z");
      EXPECT_GT(flange_from_hand.translation[2], 0.05) << file;
    }
    const Vec3 seat = pose_at_zero(*model, "world", "seat").translation;
    EXPECT_GT(seat[2], 0.3) << file << ": seat above the floor";
    EXPECT_LT(seat[2], 0.7) << file;
  }
}

TEST(Fixtures, TwoArmFixturesAreMirrorImages) {
  // The left arm's base is the right arm's mirrored in the x-z plane (y -> -y).
  for (const std::string file :
       {"avatar.urdf", "operator_initial.urdf", "operator_optimized.urdf"}) {
    const auto model = load(file);
    ASSERT_TRUE(model) << file;
    const Transform right = pose_at_zero(*model, "world", "right_panda_link0");
    const Transform left = pose_at_zero(*model, "world", "left_panda_link0");
    expect_vec_near(left.translation,
                    {right.translation[0], -right.translation[1], right.translation[2]}, 1e-9,
                    file + " base position");
    for (int c : {0, 2}) {
      const Vec3 r = column(right.rotation, c);
      expect_vec_near(column(left.rotation, c), {r[0], -r[1], r[2]}, 1e-9,
                      file + " base axis " + std::to_string(c));
    }
  }
}

/// Runs `generator` (python3, fixtures/tools) with --out into a scratch folder and expects
/// exactly `files` there, each byte for byte the committed one in `committed_dir`.
void expectGeneratorWritesTheCommittedFiles(const std::string& generator,
                                            const fs::path& committed_dir,
                                            const std::vector<std::string>& files) {
  if (std::system("command -v python3 > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "python3 is not on the PATH";
  }
  const fs::path out_dir =
      fs::temp_directory_path() /
      ("hil_" + fs::path(generator).stem().string() + "_" + std::to_string(::getpid()));
  fs::remove_all(out_dir);
  fs::create_directories(out_dir);
  const fs::path script = fs::path(HIL_SOURCE_DIR) / "fixtures" / "tools" / generator;
  const std::string command =
      "python3 \"" + script.string() + "\" --out \"" + out_dir.string() + "\"";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  for (const auto& file : files) {
    const std::string committed = read_bytes(committed_dir / file);
    const std::string generated = read_bytes(out_dir / file);
    EXPECT_FALSE(generated.empty()) << file;
    EXPECT_TRUE(committed == generated)
        << file << " differs from the generator's output: run fixtures/tools/" << generator;
  }
  // No stray outputs: the generator writes exactly the committed set.
  std::size_t count = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(out_dir)) {
    ++count;
  }
  EXPECT_EQ(count, files.size());
  fs::remove_all(out_dir);
}

TEST(Fixtures, GeneratorOutputMatchesTheCommittedFiles) {
  expectGeneratorWritesTheCommittedFiles("make_urdf.py", fixture_dir(), kFixtureFiles);
}

TEST(Fixtures, MotionGeneratorOutputMatchesTheCommittedMotions) {
  expectGeneratorWritesTheCommittedFiles(
      "make_peg_in_hole_motion.py", fs::path(HIL_SOURCE_DIR) / "fixtures" / "motions",
      {"peg-in-hole-left.csv", "peg-in-hole-right.csv", "peg-in-hole-no-haptics-right.csv"});
}

TEST(Fixtures, Fig7MotionGeneratorOutputMatchesTheCommittedMotions) {
  expectGeneratorWritesTheCommittedFiles("make_fig7_motion.py",
                                         fs::path(HIL_SOURCE_DIR) / "fixtures" / "motions",
                                         {"fig7-strokes-left.csv", "fig7-strokes-right.csv"});
}

}  // namespace
