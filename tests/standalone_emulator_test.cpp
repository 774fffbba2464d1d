// `hil emulate`'s devices in-process (hil/devices/standalone.hpp): the world stepped at 1 kHz in
// a thread of the test, the real drivers in the test's thread over the real wires. The SVH
// driver homes each channel against the hard stop that SimHandChannelPhysics adds below the
// simulated hand's open end, so its readings after homing are the home settings' idle
// positions, worked out here from drivers/svh/svh_protocol.hpp's table by hand:
//   idle [rad] = |idle_offset - zero_offset| x range / (max_offset - min_offset),
//   zero = max_offset (direction +1) or min_offset (-1).
// The URI rules of the serve routines are checked without opening anything they refuse.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "drivers/monotonic_clock.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "hil/devices/registry.hpp"
#include "hil/devices/standalone.hpp"

namespace hil::devices {
namespace {

StandaloneOptions options() {
  StandaloneOptions o;
  o.urdf_path = std::string(HIL_SOURCE_DIR) + "/fixtures/urdf/panda_ft_hand.urdf";
  return o;
}

/// Steps `host` every 1 ms against absolute deadlines until destroyed.
class Stepper {
 public:
  explicit Stepper(StandaloneEmulators& host) : host_(host) {
    thread_ = std::thread([this] {
      drivers::TimeNs deadline = drivers::monotonicNs();
      while (!stop_.load()) {
        host_.step();
        deadline += 1'000'000;
        drivers::sleepUntilNs(deadline);
      }
    });
  }
  ~Stepper() {
    stop_.store(true);
    thread_.join();
  }
  Stepper(const Stepper&) = delete;
  Stepper& operator=(const Stepper&) = delete;

 private:
  StandaloneEmulators& host_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

TEST(StandaloneEmulators, TheSvhDriverHomesAgainstTheEmulatedHardStops) {
  StandaloneEmulators host(options());
  host.serve("svh://");
  ASSERT_EQ(host.devices().size(), 1u);
  const std::string endpoint = host.devices()[0]->endpoint();
  ASSERT_EQ(endpoint.rfind("svh: /dev/pts/", 0), 0u) << endpoint;
  const std::string pty = endpoint.substr(5);
  Stepper stepper(host);
  drivers::SvhHandConfig c;
  c.uri = "svh://" + pty;
  drivers::SvhHand hand("test/svh", c);
  hand.configure();  // firmware info, enable sequence, homing of all 9 channels
  hand.activate();
  controllers::HandState s;
  ASSERT_TRUE(hand.read(drivers::monotonicNs(), s).ok());
  EXPECT_TRUE(s.homed);
  // Channel order of the protocol: thumb flexion, thumb opposition, index distal, index
  // proximal, middle distal, middle proximal, ring, pinky, spread.
  const double idle[9] = {
      10'000 * 0.97 / 170'000,  // (-15000) - (-5000), range 0.97 over 170000 ticks
      10'000 * 0.99 / 145'000,  // (-15000) - (-5000), 0.99 over 145000
      6'000 * 1.33 / 45'000,    // (-8000) - (-2000), 1.33 over 45000
      6'000 * 0.8 / 40'000,     // direction -1: 8000 - 2000, 0.8 over 40000
      6'000 * 1.33 / 45'000,    //
      6'000 * 0.8 / 40'000,     //
      6'000 * 0.98 / 45'000,    //
      6'000 * 0.98 / 45'000,    //
      23'000 * 0.58 / 45'000,   // (-25000) - (-2000), 0.58 over 45000
  };
  // A channel's homing ends within 1000 ticks of idle (the driver's criterion) and the next
  // channel's begins, with the homed ones commanded to idle: so every channel but the last
  // homed (the pinky, kHomingOrder) stands at idle to the tick (< 3.2e-5 rad); the pinky,
  // held where activate() found it, is within 1000 ticks below idle (0.98 / 45 rad = 0.0218),
  // approaching from the hard stop's side.
  for (int k = 0; k < 500; ++k) {
    (void)hand.read(drivers::monotonicNs(), s);
    drivers::sleepNs(1'000'000);
  }
  for (std::size_t i = 0; i < 9; ++i) {
    if (i == 7) continue;
    EXPECT_NEAR(s.position[i], idle[i], 1e-4) << i;
  }
  EXPECT_LE(s.position[7], idle[7] + 1e-4);
  EXPECT_GE(s.position[7], idle[7] - 1'000 * 0.98 / 45'000 - 1e-4);
  // A move inside the range goes to the simulated hand and comes back through the encoder.
  controllers::HandCommand cmd;
  for (std::size_t i = 0; i < 9; ++i) cmd.position_d[i] = s.position[i];
  cmd.position_d[2] = 0.5;  // index distal
  for (int k = 0; k < 3000 && std::abs(s.position[2] - 0.5) > 1e-4; ++k) {
    // Not asserted per cycle: a machine that starves either thread for the driver's 100 ms
    // timeout reports a cycle disconnected, as it would with the real hand.
    (void)hand.write(drivers::monotonicNs(), cmd);
    (void)hand.read(drivers::monotonicNs(), s);
    drivers::sleepNs(1'000'000);
  }
  EXPECT_NEAR(s.position[2], 0.5, 1e-4);
  EXPECT_NEAR(s.position[3], idle[3], 1e-3);  // the others hold
  hand.shutdown();
}

TEST(StandaloneEmulators, ServeRefusesWhatItCannotServeNamingThePart) {
  StandaloneEmulators host(options());
  const auto refusal = [&](const std::string& uri) {
    try {
      host.serve(uri);
    } catch (const DeviceError& e) {
      return std::string(e.what());
    }
    return std::string("(served)");
  };
  EXPECT_EQ(refusal("hexe://192.168.1.1"),
            "'hexe://192.168.1.1': host '192.168.1.1' is not an IPv4 loopback address (hil "
            "emulate serves 127.0.0.0/8 only: this bench never sends off loopback; e.g. "
            "127.0.0.1)");
  EXPECT_NE(refusal("netft://[::1]:5000").find("host '::1' is not an IPv4 loopback"),
            std::string::npos);
  EXPECT_NE(refusal("hexe://127.0.0.1:0/x").find("unexpected path '/x'"), std::string::npos);
  EXPECT_NE(refusal("svh://?a=1").find("write svh:// alone"), std::string::npos);
  EXPECT_NE(refusal("fci://10.0.0.2").find("host '10.0.0.2' is not an IPv4 loopback address"),
            std::string::npos);
  EXPECT_NE(refusal("fci://127.0.0.2?realtime=ignore").find("write fci://ADDRESS alone"),
            std::string::npos);
  EXPECT_EQ(refusal("senseglove://right"),
            "'senseglove://right': scheme 'senseglove': no standalone emulator for it (hil "
            "emulate serves fci://, hexe://, netft://, svh://, smp+unix://)");
  EXPECT_NE(refusal("127.0.0.1:49152").find("not a device URI"), std::string::npos);
  // A socket path in a folder that does not exist: refused, nothing created.
  EXPECT_NE(refusal("smp+unix:///tmp/hil-no-such-folder/x.sock").find("cannot listen there"),
            std::string::npos);
  EXPECT_TRUE(host.devices().empty());
}

TEST(StandaloneEmulators, TheSocketFileGoesWithTheEmulatorButNotAReplacedOne) {
  char folder[] = "/tmp/hil_standalone_XXXXXX";
  ASSERT_NE(::mkdtemp(folder), nullptr);
  const std::string path = std::string(folder) + "/sih.sock";
  {
    StandaloneEmulators host(options());
    host.serve("smp+unix://" + path);
    struct stat st {};
    ASSERT_EQ(::lstat(path.c_str(), &st), 0);
    EXPECT_TRUE(S_ISSOCK(st.st_mode));
  }
  struct stat st {};
  EXPECT_NE(::lstat(path.c_str(), &st), 0);  // removed on the way out
  {
    StandaloneEmulators host(options());
    host.serve("smp+unix://" + path);
    // Someone replaced the socket file meanwhile: it is theirs, and stays.
    ASSERT_EQ(::unlink(path.c_str()), 0);
    FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
  }
  EXPECT_EQ(::lstat(path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISREG(st.st_mode));
  ::unlink(path.c_str());
  ::rmdir(folder);
}

}  // namespace
}  // namespace hil::devices
