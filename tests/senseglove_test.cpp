// The SenseGlove driver against the SGCore stand-in: URI parsing; the serial-port permission
// check (dialout); sensor data -> GloveState and brakes -> SG_FFBCmd levels, worked out by hand;
// the driver end to end over a simulated DK1 (angles follow the human, brakes engage and
// release, a silent glove is disconnected); SenseCom not running, no glove of that hand.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <thread>

#include "drivers/senseglove/sgcore_api.hpp"
#include "drivers/sim/sim_glove.hpp"
#include "tests/support/sgcore_shim/sim_glove_device.hpp"
#include "tests/support/sim_hand_rig.hpp"

namespace hil::drivers::senseglove {
namespace {

using controllers::GloveCommand;
using controllers::GloveState;

// ---- URI ------------------------------------------------------------------------------------

TEST(SenseGloveUri, HandAndPort) {
  GloveUriParse p = parseGloveUri("senseglove://right");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_TRUE(p.endpoint.right_handed);
  EXPECT_TRUE(p.endpoint.port.empty());
  p = parseGloveUri("senseglove://left/?port=/dev/ttyACM1");
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_FALSE(p.endpoint.right_handed);
  EXPECT_EQ(p.endpoint.port, "/dev/ttyACM1");
  EXPECT_NE(parseGloveUri("senseglove://middle").error.find("right or left"), std::string::npos);
  EXPECT_NE(parseGloveUri("sg://right").error.find("expected senseglove://"), std::string::npos);
  EXPECT_NE(parseGloveUri("senseglove://right?port=ttyACM0").error.find("device path"),
            std::string::npos);
  EXPECT_NE(parseGloveUri("senseglove://right?rate=5").error.find("unknown query key 'rate'"),
            std::string::npos);
}

// ---- serial permissions ---------------------------------------------------------------------

int deny(const char*, int) {
  errno = EACCES;
  return -1;
}
int missing(const char*, int) {
  errno = ENOENT;
  return -1;
}
int allow(const char*, int) { return 0; }

TEST(SenseGloveSerial, ADeniedPortSaysDialout) {
  const SerialCheck c = checkSerialAccess({"/dev/ttyACM0"}, true, &deny);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.error.find("/dev/ttyACM0"), std::string::npos) << c.error;
  EXPECT_NE(c.error.find("add yourself to the dialout group"), std::string::npos) << c.error;
}

TEST(SenseGloveSerial, NamedPortMustExistGlobbedPortsNeedNot) {
  const SerialCheck named = checkSerialAccess({"/dev/ttyACM7"}, true, &missing);
  EXPECT_FALSE(named.ok);
  EXPECT_NE(named.error.find("is the glove plugged in"), std::string::npos) << named.error;
  EXPECT_TRUE(checkSerialAccess({"/dev/ttyACM7"}, false, &missing).ok);
  EXPECT_TRUE(checkSerialAccess({}, false, &deny).ok);  // none there: maybe Bluetooth
  EXPECT_TRUE(checkSerialAccess({"/dev/ttyACM0"}, true, &allow).ok);
  // Of globbed ports one usable is enough; all denied is the dialout problem.
  int calls = 0;
  static int* counter = nullptr;
  counter = &calls;
  const AccessFn second_denied = [](const char*, int) {
    if ((*counter)++ == 1) {
      errno = EACCES;
      return -1;
    }
    return 0;
  };
  EXPECT_TRUE(checkSerialAccess({"/dev/ttyACM0", "/dev/ttyACM1"}, false, second_denied).ok);
  EXPECT_FALSE(checkSerialAccess({"/dev/ttyACM0", "/dev/ttyACM1"}, false, &deny).ok);
}

TEST(SenseGloveSerial, ARealFileWithoutPermissionIsDeniedByAccess) {
  if (::geteuid() == 0) GTEST_SKIP() << "root passes every permission check";
  char path[] = "/tmp/hil_senseglove_XXXXXX";
  const int fd = ::mkstemp(path);
  ASSERT_GE(fd, 0);
  ::close(fd);
  ASSERT_EQ(::chmod(path, 0), 0);
  const SerialCheck c = checkSerialAccess({path}, true, &::access);
  ::unlink(path);
  EXPECT_FALSE(c.ok);
  EXPECT_NE(c.error.find("dialout"), std::string::npos) << c.error;
}

// ---- mapping --------------------------------------------------------------------------------

struct FakeSensorData {
  std::vector<std::vector<float>> sensorAngles;
};

TEST(SenseGloveMapping, SensorAnglesFingerMajorProximalToDistal) {
  FakeSensorData d;
  d.sensorAngles.assign(5, std::vector<float>(4, 0.0f));
  d.sensorAngles[0][0] = 0.5f;    // thumb, most proximal
  d.sensorAngles[1][2] = 1.25f;   // index, third
  d.sensorAngles[4][3] = -0.25f;  // pinky, most distal
  GloveState s;
  ASSERT_TRUE(toGloveAngles(d, s));
  EXPECT_EQ(s.angle[0], 0.5);     // f 0, j 0
  EXPECT_EQ(s.angle[6], 1.25);    // f 1 * 4 + j 2
  EXPECT_EQ(s.angle[19], -0.25);  // f 4 * 4 + j 3
  EXPECT_EQ(s.angle[7], 0.0);
  d.sensorAngles.pop_back();  // four fingers: malformed
  EXPECT_FALSE(toGloveAngles(d, s));
  d.sensorAngles.assign(5, std::vector<float>(3, 0.0f));
  EXPECT_FALSE(toGloveAngles(d, s));
}

TEST(SenseGloveMapping, BrakesToForceFeedbackLevels) {
  constexpr std::array<int, 5> full = ffbLevels({true, false, true, false, false}, 100);
  EXPECT_EQ(full, (std::array<int, 5>{100, 0, 100, 0, 0}));
  EXPECT_EQ(ffbLevels({false, true, false, false, true}, 60),
            (std::array<int, 5>{0, 60, 0, 0, 60}));
  EXPECT_EQ(ffbLevels({true, true, true, true, true}, 150),
            (std::array<int, 5>{100, 100, 100, 100, 100}));
}

// ---- the driver over the simulated glove -----------------------------------------------------

sim::SimGloveConfig quiet() {
  sim::SimGloveConfig c;
  c.noise_rad = 0.0;
  return c;
}

struct Bench {
  Bench()
      : world(test::avatarOnlyWorld()),
        sim_glove(world, "sim/glove", quiet()),
        device(world, sim_glove, /*right=*/true) {}
  SenseGloveConfig config(std::string uri = "senseglove://right") {
    SenseGloveConfig c;
    c.uri = std::move(uri);
    c.access_fn = &allow;
    c.list_ports = [] { return std::vector<std::string>{"/dev/ttyACM0"}; };
    c.timeout = 200'000'000;
    return c;
  }
  /// Waits (wall clock) until `done` or 2 s.
  template <typename F>
  static bool waitFor(F done) {
    for (int i = 0; i < 2000; ++i) {
      if (done()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return done();
  }
  sim::World world;
  sim::SimGlove sim_glove;
  sgcore_shim::SimGloveDevice device;
};

TEST(SenseGlove, AnglesFollowTheSimulatedGlove) {
  Bench b;
  SenseGloveDriver glove("glove/right", b.config());
  GloveState s;
  EXPECT_EQ(glove.read(0, s).code, StatusCode::kRefused);  // unconfigured
  glove.configure();
  glove.activate();
  b.device.setHumanFlexion({0.5, 1.0, 0.0, 0.25, 1.0});
  b.device.step(10);  // two 200 Hz samples
  const GloveState truth = b.device.simState();
  ASSERT_GT(truth.angle[5], 0.0);
  ASSERT_TRUE(Bench::waitFor([&] {
    return glove.read(0, s).ok() &&
           s.angle[5] == static_cast<double>(static_cast<float>(truth.angle[5]));
  }));
  for (std::size_t i = 0; i < controllers::kGloveJoints; ++i) {
    // the SDK hands out floats: equal to the float of the truth
    EXPECT_EQ(s.angle[i], static_cast<double>(static_cast<float>(truth.angle[i]))) << i;
  }
  EXPECT_GT(s.time, 0);
  glove.shutdown();
}

TEST(SenseGlove, BrakesReachTheGloveAsLevelsAndRelease) {
  Bench b;
  SenseGloveConfig c = b.config();
  c.brake_level = 80;
  SenseGloveDriver glove("glove/right", c);
  glove.configure();
  glove.activate();
  GloveCommand cmd;
  cmd.brake = {false, true, false, false, true};
  ASSERT_TRUE(glove.write(0, cmd).ok());
  ASSERT_TRUE(Bench::waitFor([&] { return b.device.lastLevels()[1] == 80; }));
  EXPECT_EQ(b.device.lastLevels(), (std::array<int, 5>{0, 80, 0, 0, 80}));
  b.device.step(5);
  EXPECT_TRUE(b.device.simState().brake_engaged[4]);  // the simulated brake engaged
  GloveState s;
  ASSERT_TRUE(Bench::waitFor([&] { return glove.read(0, s).ok() && s.brake_engaged[1]; }));
  const int sent = b.device.hapticsReceived();
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(b.device.hapticsReceived(), sent);  // latched: sent on change only
  glove.deactivate();                           // releases
  ASSERT_TRUE(Bench::waitFor([&] { return b.device.lastLevels()[1] == 0; }));
  EXPECT_EQ(glove.write(0, cmd).code, StatusCode::kRefused);
  glove.shutdown();
}

TEST(SenseGlove, ASilentGloveIsDisconnected) {
  Bench b;
  SenseGloveDriver glove("glove/right", b.config());
  glove.configure();
  GloveState s;
  ASSERT_TRUE(Bench::waitFor([&] { return glove.read(0, s).ok(); }));
  b.device.setSilent(true);
  ASSERT_TRUE(Bench::waitFor([&] { return glove.read(0, s).code == StatusCode::kDisconnected; }));
  EXPECT_GT(glove.badSamples(), 0u);
  b.device.setSilent(false);
  ASSERT_TRUE(Bench::waitFor([&] { return glove.read(0, s).ok(); }));
  glove.shutdown();
}

TEST(SenseGlove, ConfigureSaysWhatIsMissing) {
  Bench b;
  {
    SenseGloveDriver left("glove/left", b.config("senseglove://left"));
    try {
      left.configure();
      FAIL();
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find("no left-handed SenseGlove"), std::string::npos)
          << e.what();
    }
  }
  {
    sgcore_shim::SimGloveDevice::setSenseComRunning(false);
    SenseGloveDriver glove("glove/right", b.config());
    try {
      glove.configure();
      FAIL();
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find("SenseCom is not running"), std::string::npos)
          << e.what();
    }
    sgcore_shim::SimGloveDevice::setSenseComRunning(true);
  }
  {
    SenseGloveConfig c = b.config("senseglove://right?port=/dev/ttyACM3");
    c.access_fn = &deny;  // checked before SGCore is asked: the glove exists, yet it fails
    SenseGloveDriver glove("glove/right", c);
    try {
      glove.configure();
      FAIL();
    } catch (const ConfigurationError& e) {
      EXPECT_NE(std::string(e.what()).find("add yourself to the dialout group"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(glove.lifecycle(), Lifecycle::kUnconfigured);
  }
  EXPECT_THROW(SenseGloveDriver("g", b.config("senseglove://up")), ConfigurationError);
}

}  // namespace
}  // namespace hil::drivers::senseglove
