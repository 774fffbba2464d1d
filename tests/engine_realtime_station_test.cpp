// The station rehearsal (issue 16, items 3 and 6): the avatar station's hardware as one process,
// `hil emulate --world fixtures/worlds/bimanual.yaml --station avatar` (a child of this test),
// and the control side in this one: tests/data/realtime/station-sim.yaml with its stations line
// replaced by the line the child prints, so every avatar device is a real URI behind its real
// driver over a real wire: both arms fci:// (the FCI driver over the wire-backed libfranka
// stand-in, FCI protocol 5 on 127.0.0.2 and 127.0.0.3), both wrist sensors hexe:// (RDT over
// UDP on the same addresses), the right hand svh:// (the SVH driver on the child's
// pseudo-terminal), the left hand smp+unix:// (the SMP driver on the child's Unix socket).
//
// The paper's order of work: first `hil calibrate-ft` on each side's served arm and sensor
// (both sides at once, over the same wires; a real sensor needs a calibration measured on it),
// then the run with those files.
//
// What is checked: the stations line is what the child serves (each URI's kind and address);
// each calibration recovers what avatar.urdf has beyond its sensor (the hand-written fixtures'
// mass and centre of mass) and the served sensors' zero bias; the run is real time on the
// robots' clocks (each arm's loop ran the 4 s at 1 kHz: 3800-4200 cycles); and its verdicts
// are those of the all-simulated twin (station-sim.yaml as shipped, lockstep), with every
// device answering. Then the child stops on SIGTERM with exit 0, its FCI servers having counted
// two connections and two motions each (the calibration's, the run's) and no bad datagram.
//
// ~25 s (calibration ~11 s, the run 4 s plus its set-up, the SVH homing). Real time across two
// processes: on a loaded 2-core machine run it with `chrt -f 50` (RUN_SERIAL in CI).
// Not built where the real libfranka is (the stand-in would clash with it).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hil/calibration/calibration_file.hpp"
#include "hil/calibration/ft_calibration_routine.hpp"
#include "hil/cli/calibrate_command.hpp"
#include "hil/engine/engine.hpp"
#include "hil/scenario/parser.hpp"
#include "tests/support/scenario_results.hpp"
#include "tests/support/stand_in_fci.hpp"

extern char** environ;

namespace hil::engine {
namespace {

using test::expectTheTwinsVerdicts;
using test::figure;

const std::string kRoot = HIL_SOURCE_DIR;

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// `hil emulate ARGS` as a child process, its stdout read line by line, stderr to a file.
class Emulator {
 public:
  Emulator(const std::vector<std::string>& args, const std::string& err_path) {
    int out[2];
    if (::pipe(out) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&fa, out[0]);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, err_path.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> argv_s{HIL_EXECUTABLE, "emulate"};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, HIL_EXECUTABLE, &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    ::close(out[1]);
    out_ = out[0];
  }
  ~Emulator() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_ >= 0) ::close(out_);
  }
  Emulator(const Emulator&) = delete;
  Emulator& operator=(const Emulator&) = delete;

  /// The next line of its stdout (without the newline), or "" after `timeout_ms` or EOF.
  std::string line(int timeout_ms) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
      if (const std::size_t nl = buffer_.find('\n'); nl != std::string::npos) {
        std::string l = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return l;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          until - std::chrono::steady_clock::now());
      pollfd p{out_, POLLIN, 0};
      if (left.count() <= 0 || ::poll(&p, 1, static_cast<int>(left.count())) <= 0) return {};
      char b[512];
      const ssize_t n = ::read(out_, b, sizeof b);
      if (n <= 0) return {};
      buffer_.append(b, static_cast<std::size_t>(n));
    }
  }

  /// SIGTERM, then its exit status (-1: it did not exit within 5 s and was killed).
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 50; ++i) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      ::usleep(100'000);
    }
    return -1;  // the destructor kills it
  }

  [[nodiscard]] bool started() const noexcept { return pid_ > 0; }

 private:
  pid_t pid_{-1};
  int out_{-1};
  std::string buffer_;
};

TEST(StationRehearsal, TheAvatarStationServedByOneProcessGivesItsTwinsVerdictsOverRealWires) {
  test::WireFci fci;
  const std::string file = kRoot + "/tests/data/realtime/station-sim.yaml";
  const std::string sim_text = readFile(file);
  const scenario::ParseResult sim = scenario::parseScenarioText(sim_text, file);
  ASSERT_TRUE(sim.ok()) << (sim.errors.empty() ? "" : sim.errors.front().str());
  const ScenarioResult twin = runScenario(*sim.scenario, RunOptions{});
  ASSERT_TRUE(twin.completed) << twin.error;
  for (const CriterionResult& c : twin.criteria) EXPECT_TRUE(c.passed) << c.id << ": " << c.actual;

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hil-station-test-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  struct RemoveDir {  // after the child is gone (declared before it), whatever the test's end
    std::filesystem::path path;
    ~RemoveDir() { std::filesystem::remove_all(path); }
  } remove_dir{dir};
  const std::string sock = (dir / "sih.sock").string();
  // --rt: the child's loop SCHED_FIFO where this process may have it (as root in CI), as the
  // run's loops below; without, it warns and runs as it is.
  Emulator emulator({"--world", kRoot + "/fixtures/worlds/bimanual.yaml", "--station", "avatar",
                     "--smp-socket", sock, "--rt"},
                    (dir / "emulate.err").string());
  ASSERT_TRUE(emulator.started());
  std::string stations;
  for (int i = 0; i < 10 && stations.empty(); ++i) {
    const std::string l = emulator.line(30'000);
    if (l.empty()) break;
    if (l.rfind("stations: ", 0) == 0) stations = l;
  }
  ASSERT_FALSE(stations.empty()) << readFile((dir / "emulate.err").string());
  // The line names what the child serves: each side's arm and sensor on its own address, the
  // hands on the pty and the socket.
  EXPECT_NE(stations.find("arms: {right: \"fci://127.0.0.2\", left: \"fci://127.0.0.3\"}"),
            std::string::npos)
      << stations;
  EXPECT_NE(stations.find("ft: {right: \"hexe://127.0.0.2:49152\", left: "
                          "\"hexe://127.0.0.3:49152\"}"),
            std::string::npos)
      << stations;
  EXPECT_TRUE(std::regex_search(stations, std::regex("right: \"svh:///dev/pts/[0-9]+\"")))
      << stations;
  EXPECT_NE(stations.find("left: \"smp+unix://" + sock + "?module=12\""), std::string::npos)
      << stations;

  // A real sensor needs a calibration measured on it: `hil calibrate-ft` on each side's arm
  // and sensor as served (both sides at once, each on its own arm's loop), with six poses at
  // engine_realtime_calibration_test's brisk pace.
  std::array<std::string, 2> cal_file;
  std::array<int, 2> cal_rc{-1, -1};
  std::array<std::string, 2> cal_err;
  {
    std::array<std::thread, 2> t;
    for (std::size_t k = 0; k < 2; ++k) {
      t[k] = std::thread([&, k] {
        const std::string side = k == 0 ? "right" : "left";
        const std::string address = k == 0 ? "127.0.0.2" : "127.0.0.3";
        cal_file[k] = (dir / (side + ".yaml")).string();
        cli::CalibrateFtOptions o;
        o.urdf_path = kRoot + "/fixtures/urdf/avatar.urdf";
        o.arm_base_link = side + "_panda_link0";
        o.arm = "fci://" + address;
        o.ft = "hexe://" + address + ":49152";
        o.sensor_name = "avatar/" + side + "/ft";
        o.out = cal_file[k];
        o.timeout_s = 60.0;
        // About the station's start posture (the world file's initial_q: palms 0.2 m above the
        // table), the wrist turned: the sensor sees gravity from six directions, and the arm
        // stays clear of the table and the torso (the default poses are a free-standing
        // Panda's).
        const controllers::Vector7d q0 = k == 0 ? (controllers::Vector7d() << -0.5033, 0.7202,
                                                   1.4694, -2.4960, 2.3843, 2.4285, 0.8430)
                                                      .finished()
                                                : (controllers::Vector7d() << 0.4215, 0.6116,
                                                   -1.4165, -2.4664, -2.4023, 2.3671, -0.9260)
                                                      .finished();
        const double s5 = k == 0 ? -1.0 : 1.0;  // joint 5 away from its limit
        // The last pose is the start posture itself: the run starts where its twin does.
        const std::array<std::array<double, 3>, 6> wrist{
            {{0, 0, 1.0}, {0, 0, -1.0}, {0, 0.5, 0}, {0, -0.5, 0}, {0.6 * s5, 0, 0}, {0, 0, 0}}};
        for (const auto& d : wrist) {
          controllers::Vector7d q = q0;
          q[4] += d[0];
          q[5] += d[1];
          q[6] += d[2];
          o.routine.poses.push_back(q);
        }
        o.routine.max_joint_speed = 1.0;
        o.routine.min_move_time = 0.8;
        o.routine.settle_time = 0.3;
        std::ostringstream out, err;
        cal_rc[k] = cli::calibrateFtCommand(o, out, err);
        cal_err[k] = err.str();
      });
    }
    for (std::thread& th : t) th.join();
  }
  if (cal_rc[0] != 0 || cal_rc[1] != 0) {
    (void)emulator.stop();
    FAIL() << "calibration: right " << cal_rc[0] << ": " << cal_err[0] << "left " << cal_rc[1]
           << ": " << cal_err[1] << "the station process:\n"
           << readFile((dir / "emulate.err").string());
  }
  // Measured over the wires, each is what avatar.urdf has beyond that sensor, as its
  // hand-written fixture says (fixtures/calibration/avatar-*.yaml, from the URDF: the SVH's
  // 1.3 kg and the SIH's 0.8 kg at their centres of mass), with the served sensors' zero bias:
  // within engine_realtime_calibration_test's bounds (ten times the noise's part).
  for (std::size_t k = 0; k < 2; ++k) {
    const std::string side = k == 0 ? "right" : "left";
    const calibration::CalibrationFile got = calibration::readCalibrationFile(cal_file[k]);
    const calibration::CalibrationFile want =
        calibration::readCalibrationFile(kRoot + "/fixtures/calibration/avatar-" + side + ".yaml");
    EXPECT_FALSE(got.simulated) << "measured on a device";
    const controllers::FtCalibration& g = got.result.calibration;
    const controllers::FtCalibration& w = want.result.calibration;
    EXPECT_NEAR(g.mass, w.mass, 0.02 * w.mass) << side;
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(g.com_S[i], w.com_S[i], 0.005) << side << " com " << i;
      EXPECT_NEAR(g.force_bias[i], 0.0, 0.05) << side << " force bias " << i;
      EXPECT_NEAR(g.torque_bias[i], 0.0, 0.005) << side << " torque bias " << i;
    }
  }

  // The twin with the line pasted, and those calibrations.
  const std::string sim_line = "stations: {avatar: {arms: {right: sim, left: sim}}}";
  std::string text = sim_text;
  const std::size_t at = text.find(sim_line);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, sim_line.size(),
               stations + "\ncalibration: {avatar: {right: \"" + cal_file[0] + "\", left: \"" +
                   cal_file[1] + "\"}}");
  const scenario::ParseResult real = scenario::parseScenarioText(text, file);
  ASSERT_TRUE(real.ok()) << (real.errors.empty() ? "" : real.errors.front().str()) << "\n" << text;
  ASSERT_NO_THROW(checkRunnable(*real.scenario, RunOptions{}));
  // --rt where permitted (the run is the same either way; its figures say which).
  RunOptions run_options;
  run_options.rt.enabled = true;
  const ScenarioResult r = runScenario(*real.scenario, run_options);
  ASSERT_TRUE(r.completed) << r.error;
  // Real time on the robots' clocks: each arm's loop ran the 4 s at 1 kHz (one cycle per served
  // state); the wall time is that plus the set-up (connecting, the SVH homing on its hard
  // stops).
  for (const char* loop : {"loop_avatar_left_arm_cycles", "loop_avatar_right_arm_cycles"}) {
    EXPECT_GT(figure(r, loop), 3'800.0) << loop;
    EXPECT_LT(figure(r, loop), 4'200.0) << loop;
  }
  EXPECT_GT(r.wall_s, 4.0 * 0.95);
  EXPECT_LT(r.wall_s, 4.0 * 1.05 + 8.0);
  expectTheTwinsVerdicts(r, twin);

  EXPECT_EQ(emulator.stop(), 0);
  const std::string err = readFile((dir / "emulate.err").string());
  // Each FCI server: two connections and two motions (the calibration's, the run's), no bad
  // datagrams.
  EXPECT_TRUE(std::regex_search(
      err, std::regex("fci: 127\\.0\\.0\\.2:1337 .*: 2 connections \\(0 refused, 0 closed for "
                      "bad input\\), 2 motions, .* 0 bad datagrams")))
      << err;
  EXPECT_TRUE(std::regex_search(
      err, std::regex("fci: 127\\.0\\.0\\.3:1337 .*: 2 connections \\(0 refused, 0 closed for "
                      "bad input\\), 2 motions, .* 0 bad datagrams")))
      << err;
  EXPECT_FALSE(std::filesystem::exists(sock)) << "the child removes its socket file";
}

}  // namespace
}  // namespace hil::engine
