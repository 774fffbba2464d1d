// The Bullet world: precision, construction from URDF (checked against the KDL model, a second
// implementation of the same kinematics), free fall and resting contact against hand-worked
// numbers, world-file errors, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>

#include <LinearMath/btScalar.h>

#include "controllers/arm_model.hpp"
#include "drivers/sim/world.hpp"

namespace hil::sim {
namespace {

const std::string kFixtures = std::string(HIL_SOURCE_DIR) + "/fixtures";
const std::string kPandaFtHand = kFixtures + "/urdf/panda_ft_hand.urdf";

WorldDescription singleArm(const std::string& urdf) {
  WorldDescription d;
  AssemblyDescription a;
  a.urdf_path = urdf;
  d.assemblies.push_back(a);
  return d;
}

TEST(SimWorld, BulletIsDoublePrecision) {
  // bullet-float64 and -DBT_USE_DOUBLE_PRECISION: mixing the two corrupts memory silently.
  EXPECT_EQ(sizeof(btScalar), 8u);
}

TEST(SimWorld, FindsTheArmAndItsSensor) {
  World world(singleArm(kPandaFtHand));
  ASSERT_EQ(world.armCount(), 1);
  const ArmInfo& info = world.armInfo(world.arm("panda_link0"));
  EXPECT_EQ(info.prefix, "");
  EXPECT_EQ(info.ee_link, "hand_frame");
  EXPECT_EQ(info.ft_sensor_frame, "ft_sensor_frame");
  EXPECT_DOUBLE_EQ(info.tau_max[0], 87.0);  // libfranka.md 5
  EXPECT_DOUBLE_EQ(info.dq_max[6], 2.61);
  // fixtures: the generic box hand beyond the sensor weighs 1 kg.
  EXPECT_NEAR(world.massBeyondSensor(world.arm("panda_link0")), 1.0, 1e-12);
  EXPECT_THROW((void)world.arm("left_panda_link0"), WorldError);
  EXPECT_THROW((void)world.body("no_such_link"), WorldError);
}

TEST(SimWorld, LinkPosesAgreeWithTheKdlModel) {
  World world(singleArm(kPandaFtHand));
  const ArmId arm = world.arm("panda_link0");
  const auto model = controllers::ArmModel::fromFile(kPandaFtHand, "panda_link0", "hand_frame");
  controllers::ArmData data = model.makeData();
  const Vector7d qs[] = {
      pandaReadyPose(),
      (Vector7d() << 0.3, -0.5, 0.4, -1.8, -0.6, 1.2, 0.9).finished(),
      (Vector7d() << -1.2, 0.7, -0.9, -2.4, 1.1, 2.8, -1.5).finished(),
  };
  const char* links[] = {"panda_link1", "panda_link3",     "panda_link5", "panda_link7",
                         "panda_link8", "ft_sensor_frame", "hand_base",   "hand_frame"};
  for (const Vector7d& q : qs) {
    world.setArmState(arm, q);
    for (const char* link : links) {
      const Isometry3d X_W = world.pose(world.body(link));
      const Isometry3d X_K = model.pose(data, q, model.frame(link));
      EXPECT_LT((X_W.translation() - X_K.translation()).norm(), 1e-9) << link;
      EXPECT_LT((X_W.linear() - X_K.linear()).norm(), 1e-9) << link;
    }
  }
}

TEST(SimWorld, ArmWithoutDeviceIsHeldByItsBrakes) {
  World world(singleArm(kPandaFtHand));
  const BodyId hand = world.body("hand_frame");
  const Vector3d p0 = world.pose(hand).translation();
  for (int i = 0; i < 1000; ++i) world.step();
  EXPECT_LT((world.pose(hand).translation() - p0).norm(), 1e-4);
  EXPECT_EQ(world.time(), 1'000'000'000);
  EXPECT_EQ(world.contactCount(), 0);  // no self-contact in the ready pose
}

TEST(SimWorld, FreeFallMatchesSemiImplicitEuler) {
  WorldDescription d;
  ObjectDescription ball;
  ball.name = "ball";
  ball.shape = ShapeKind::kSphere;
  ball.size = Vector3d(0.05, 0, 0);
  ball.mass = 0.5;
  ball.X_WB.translation() = Vector3d(0, 0, 10);
  d.objects.push_back(ball);
  World world(d);
  const int n = 300;
  for (int i = 0; i < n; ++i) world.step();
  // v_k = -g k dt, z_k = z_0 - g dt^2 (1 + ... + k) = z_0 - g dt^2 n (n + 1) / 2.
  const double z_expected = 10.0 - 9.81 * 1e-6 * n * (n + 1) / 2.0;
  EXPECT_NEAR(world.pose(world.body("ball")).translation().z(), z_expected, 1e-9);
}

TEST(SimWorld, PushAcceleratesAnObjectByFOverM) {
  WorldDescription d;
  d.gravity_W.setZero();
  ObjectDescription box;
  box.name = "box";
  box.size = Vector3d(0.1, 0.1, 0.1);
  box.mass = 2.0;
  d.objects.push_back(box);
  World world(d);
  const BodyId b = world.body("box");
  for (int i = 0; i < 100; ++i) {
    world.applyExternalForce(b, Vector3d(4.0, 0, 0), world.pose(b).translation());
    world.step();
  }
  // a = F / m = 2 m/s^2; x after n steps = a dt^2 n (n + 1) / 2.
  EXPECT_NEAR(world.pose(b).translation().x(), 2.0 * 1e-6 * 100 * 101 / 2.0, 1e-9);
  EXPECT_NEAR(world.pose(b).translation().y(), 0.0, 1e-12);
}

TEST(SimWorld, BoxRestsOnTheTable) {
  WorldDescription d;
  ObjectDescription table;
  table.name = "table";
  table.size = Vector3d(1.0, 1.0, 0.05);
  table.X_WB.translation() = Vector3d(0, 0, 0.7);
  ObjectDescription box;
  box.name = "box";
  box.size = Vector3d(0.06, 0.06, 0.06);
  box.mass = 0.3;
  box.X_WB.translation() = Vector3d(0.1, 0, 0.725 + 0.03 + 0.002);  // 2 mm above the top
  d.objects = {table, box};
  World world(d);
  for (int i = 0; i < 2000; ++i) world.step();
  const Isometry3d X = world.pose(world.body("box"));
  // Resting: centre at table top + half height, within the penetration the solver leaves.
  EXPECT_NEAR(X.translation().z(), 0.725 + 0.03, 1e-3);
  EXPECT_NEAR(X.translation().x(), 0.1, 1e-4);  // no creep
  EXPECT_GT(world.contactCount(), 0);
}

TEST(SimWorld, WorldFileErrorsNameLineAndColumn) {
  try {
    (void)parseWorldDescription("objects:\n  - name: a\n    shape: cone\n", "w.yaml", "");
    FAIL() << "no exception";
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("w.yaml:3:12"), std::string::npos) << e.what();
  }
  try {
    (void)parseWorldDescription("gravity: [0, 0, -9.81]\nsolvr: {}\n", "w.yaml", "");
    FAIL() << "no exception";
  } catch (const WorldError& e) {
    EXPECT_NE(std::string(e.what()).find("w.yaml:2:1: unknown key 'solvr'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW((void)parseWorldDescription("assemblies:\n  - urdf: missing.urdf\n", "w.yaml", "."),
               WorldError);
}

std::string worldErrorOf(const std::string& yaml, const std::string& base_dir = "") {
  try {
    (void)parseWorldDescription(yaml, "w.yaml", base_dir);
  } catch (const WorldError& e) {
    return e.what();
  }
  return "(no error)";
}

// Found by tests/fuzz/world_fuzz.cpp: a list where yaml-cpp expects text (here a key, left by a
// stray comma in a flow map) threw yaml-cpp's own exception, which the engine does not catch.
TEST(SimWorld, WorldFileValuesThatAreNotTextAreErrors) {
  EXPECT_EQ(
      worldErrorOf("objects:\n  - {name: can, shape: sphere, radius: 1, xyz: ,[0.5, 0, 0.3]}\n"),
      "w.yaml:2:49: a key must be text");
  EXPECT_EQ(worldErrorOf("objects:\n  - {name: [a], shape: box}\n"),
            "w.yaml:2:12: 'name' must be text");
  EXPECT_EQ(worldErrorOf("objects:\n  - {name: a, shape: {box: 1}}\n"),
            "w.yaml:2:22: 'shape' must be text");
  EXPECT_EQ(worldErrorOf("assemblies:\n  - urdf: [a.urdf]\n"), "w.yaml:2:11: 'urdf' must be text");
}

// yaml-cpp reads .nan and .inf as numbers. A NaN iteration count was undefined behaviour (the
// cast to int), a NaN gravity or angle went into the world unchecked.
TEST(SimWorld, WorldFileNumbersMustBeFinite) {
  EXPECT_EQ(worldErrorOf("solver: {iterations: .nan}\n"),
            "w.yaml:1:22: 'iterations' must be a finite number");
  EXPECT_EQ(worldErrorOf("gravity: [0, .NaN, -9.81]\n"),
            "w.yaml:1:14: 'gravity' must be a finite number");
  EXPECT_EQ(worldErrorOf("objects:\n  - {name: a, shape: sphere, radius: 1, rpy: [.inf, 0, 0]}\n"),
            "w.yaml:2:47: 'object.rpy' must be a finite number");
  EXPECT_EQ(worldErrorOf("objects:\n  - {name: a, shape: sphere, radius: 1, mass: .inf}\n"),
            "w.yaml:2:47: 'mass' must be a finite number");
}

TEST(SimWorld, WorldFileUrdfPathTooLongIsAnError) {
  // A file name of 300 characters: stat() says ENAMETOOLONG, which std::filesystem::exists
  // threw as its own exception.
  const std::string error =
      worldErrorOf("assemblies:\n  - urdf: " + std::string(300, 'x') + ".urdf\n", ".");
  EXPECT_EQ(error.rfind("w.yaml:2:11: no such URDF", 0), 0u) << error;
}

TEST(SimWorld, WorldFileBoxWithAHole) {
  // The parser read `hole` but its list of known keys refused it.
  const WorldDescription d = parseWorldDescription(
      "objects:\n  - {name: tube, shape: box, size: [0.026, 0.026, 0.18], hole: [0.02, 0.02, 0]}\n",
      "w.yaml", "");
  ASSERT_EQ(d.objects.size(), 1u);
  EXPECT_EQ(d.objects[0].hole, Eigen::Vector2d(0.02, 0.02));
  EXPECT_EQ(
      worldErrorOf("objects:\n  - {name: t, shape: box, size: [0.02, 0.02, 0.1], hole: [0.03, "
                   "0.01, 0]}\n"),
      "w.yaml:2:58: the hole [x, y, 0] must be positive and smaller than the box in x and y");
}

TEST(SimWorld, LoadsTheBimanualWorldFile) {
  const WorldDescription d = loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
  World world(d);
  EXPECT_EQ(world.armCount(), 4);
  EXPECT_TRUE(world.hasBody("table"));
  EXPECT_TRUE(world.hasBody("avatar/right_hand_frame"));
  EXPECT_TRUE(world.hasBody("operator/left_hand_frame"));
  for (int i = 0; i < 500; ++i) world.step();  // objects settle without flying off
  for (const ObjectDescription& o : d.objects) {
    if (o.mass <= 0.0) continue;
    const Vector3d p = world.pose(world.body(o.name)).translation();
    EXPECT_LT((p - o.X_WB.translation()).norm(), 0.01) << o.name;
  }
}

// --- a world per station (drivers/sim/README.md, "Stations") ---

TEST(SimWorld, TheBimanualWorldFileSplitsIntoItsTwoStationsByTheDefaultRule) {
  // No `station:` in the file: the assembly named operator is the operator's; the avatar's
  // assembly, the table and the three objects are the avatar's.
  const WorldDescription d = loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
  const WorldDescription op = stationWorld(d, Station::kOperator);
  const WorldDescription av = stationWorld(d, Station::kAvatar);
  ASSERT_EQ(op.assemblies.size(), 1u);
  EXPECT_EQ(op.assemblies[0].name, "operator");
  EXPECT_TRUE(op.objects.empty());
  ASSERT_EQ(av.assemblies.size(), 1u);
  EXPECT_EQ(av.assemblies[0].name, "avatar");
  ASSERT_EQ(av.objects.size(), 4u);
  EXPECT_EQ(av.objects[0].name, "table");
  EXPECT_EQ(av.gravity_W, d.gravity_W);

  const World whole(d), op_world(op), av_world(av);
  EXPECT_EQ(op_world.armCount(), 2);
  EXPECT_EQ(av_world.armCount(), 2);
  EXPECT_TRUE(op_world.hasBody("operator/right_hand_frame"));
  EXPECT_FALSE(op_world.hasBody("avatar/right_hand_frame"));
  EXPECT_FALSE(op_world.hasBody("table"));
  EXPECT_TRUE(av_world.hasBody("table"));
  EXPECT_FALSE(av_world.hasBody("operator/left_hand_frame"));
  // Built alone, a station's bodies are where the whole file puts them (the same frame W).
  for (const char* link : {"operator/right_hand_frame", "operator/left_panda_link4"}) {
    EXPECT_TRUE(op_world.pose(op_world.body(link)).isApprox(whole.pose(whole.body(link)), 1e-15))
        << link;
  }
  for (const char* link : {"avatar/left_hand_frame", "can"}) {
    EXPECT_TRUE(av_world.pose(av_world.body(link)).isApprox(whole.pose(whole.body(link)), 1e-15))
        << link;
  }
}

TEST(SimWorld, StationKeyPlacesABodyAndAContradictionNamesLineAndColumn) {
  const std::string urdf = "urdf: " + kPandaFtHand + "\n";
  const WorldDescription d = parseWorldDescription(
      "assemblies:\n"
      "  - " +
          urdf + "  - {" + urdf.substr(0, urdf.size() - 1) +
          ", name: spare, station: operator}\n"
          "  - " +
          urdf +
          "    name: avatar\n"
          "objects:\n"
          "  - {name: handle_rest, shape: sphere, radius: 0.1, station: operator}\n"
          "  - {name: cup, shape: sphere, radius: 0.1}\n"
          "  - {name: plate, shape: sphere, radius: 0.1, station: avatar}\n",
      "w.yaml", "");
  ASSERT_EQ(d.assemblies.size(), 3u);
  EXPECT_EQ(stationOf(d.assemblies[0]), Station::kAvatar);    // unnamed: the avatar's
  EXPECT_EQ(stationOf(d.assemblies[1]), Station::kOperator);  // by its key
  EXPECT_EQ(stationOf(d.assemblies[2]), Station::kAvatar);    // by its name
  ASSERT_EQ(d.objects.size(), 3u);
  EXPECT_EQ(stationOf(d.objects[0]), Station::kOperator);
  EXPECT_EQ(stationOf(d.objects[1]), Station::kAvatar);
  EXPECT_EQ(stationOf(d.objects[2]), Station::kAvatar);
  const WorldDescription op = stationWorld(d, Station::kOperator);
  ASSERT_EQ(op.assemblies.size(), 1u);
  EXPECT_EQ(op.assemblies[0].name, "spare");
  ASSERT_EQ(op.objects.size(), 1u);
  EXPECT_EQ(op.objects[0].name, "handle_rest");

  const auto error = [](const std::string& yaml) {
    try {
      (void)parseWorldDescription(yaml, "w.yaml", "");
    } catch (const WorldError& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  // "    station: avatar": the value starts in column 14 of line 4.
  const std::string contradiction =
      error("assemblies:\n  - " + urdf + "    name: operator\n    station: avatar\n");
  EXPECT_NE(contradiction.find("w.yaml:4:14: the assembly 'operator' is the operator station's"),
            std::string::npos)
      << contradiction;
  // "  - {name: a, shape: sphere, radius: 0.1, station: kitchen}": column 52.
  const std::string bad_value =
      error("objects:\n  - {name: a, shape: sphere, radius: 0.1, station: kitchen}\n");
  EXPECT_NE(bad_value.find("w.yaml:2:52: 'station' must be operator or avatar"), std::string::npos)
      << bad_value;
  // A scenario names objects without their station: a name is one object.
  const std::string twice = error(
      "objects:\n  - {name: a, shape: sphere, radius: 0.1}\n"
      "  - {name: a, shape: sphere, radius: 0.2, station: operator}\n");
  EXPECT_NE(twice.find("w.yaml:3:12: object name 'a' is used twice"), std::string::npos) << twice;
}

TEST(SimWorld, AViewOfTwoWorldsNumbersTheirObjectsInOrder) {
  const WorldDescription d = loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
  World op(stationWorld(d, Station::kOperator)), av(stationWorld(d, Station::kAvatar));
  for (int k = 0; k < 200; ++k) {  // the arms sag on their brakes, the objects settle
    op.step();
    av.step();
  }
  PoseSample s_op, s_av, both;
  op.preparePoseSample(s_op);
  av.preparePoseSample(s_av);
  const WorldView view(std::vector<const World*>{&op, &av});
  view.preparePoseSample(both, 512);
  op.samplePoses(s_op);
  av.samplePoses(s_av);
  view.samplePoses(both);
  ASSERT_TRUE(both.valid);
  ASSERT_EQ(both.X_WO.size(), s_op.X_WO.size() + s_av.X_WO.size());
  for (std::size_t i = 0; i < s_op.X_WO.size(); ++i) {
    EXPECT_TRUE(both.X_WO[i].isApprox(s_op.X_WO[i], 0.0)) << i;
  }
  for (std::size_t i = 0; i < s_av.X_WO.size(); ++i) {
    EXPECT_TRUE(both.X_WO[s_op.X_WO.size() + i].isApprox(s_av.X_WO[i], 0.0)) << i;
  }
  // The objects resting on the table touch it; the operator's world has nothing touching.
  EXPECT_EQ(s_op.contact_count, 0u);
  EXPECT_GT(s_av.contact_count, 0u);
  EXPECT_EQ(both.contact_count, s_op.contact_count + s_av.contact_count);

  // Shapes: each owner's object index points at its pose in the view's sample.
  struct Check final : ShapeVisitor {
    const PoseSample* sample{nullptr};
    int shapes{0}, objects_past_operator{0};
    std::size_t operator_objects{0};
    void shape(const ShapeOwner& owner, const ShapePrimitive&) override {
      ++shapes;
      ASSERT_GE(owner.object, 0);
      ASSERT_LT(static_cast<std::size_t>(owner.object), sample->X_WO.size());
      if (owner.name == "table") {
        // fixtures/worlds/bimanual.yaml: the table's centre at (0.75, 0, 0.70).
        EXPECT_TRUE(sample->X_WO[static_cast<std::size_t>(owner.object)].translation().isApprox(
            Vector3d(0.75, 0, 0.70), 1e-12));
      }
      if (owner.name.starts_with("avatar/") || owner.kind == ShapeOwner::Kind::kObject) {
        EXPECT_GE(static_cast<std::size_t>(owner.object), operator_objects) << owner.name;
      }
      if (owner.name.starts_with("operator/")) {
        EXPECT_LT(static_cast<std::size_t>(owner.object), operator_objects) << owner.name;
      }
    }
  } check;
  check.sample = &both;
  check.operator_objects = s_op.X_WO.size();
  view.visitShapes(check);
  EXPECT_GT(check.shapes, 4 * 8);
}

TEST(SimWorld, SameInputsGiveBitIdenticalStates) {
  auto run = [] {
    WorldDescription d = loadWorldFile(kFixtures + "/worlds/bimanual.yaml");
    World world(d);
    std::vector<double> trace;
    for (int i = 0; i < 500; ++i) {
      for (const ObjectDescription& o : d.objects) {
        if (o.mass > 0.0 && i < 100) {
          const BodyId b = world.body(o.name);
          world.applyExternalForce(b, Vector3d(0.5, 0.2, 0), world.pose(b).translation());
        }
      }
      world.step();
    }
    for (const ObjectDescription& o : d.objects) {
      const Isometry3d X = world.pose(world.body(o.name));
      trace.insert(trace.end(), X.matrix().data(), X.matrix().data() + 16);
    }
    return trace;
  };
  const std::vector<double> a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace hil::sim
