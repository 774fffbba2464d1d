#include "hil/bench/bench.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <ostream>
#include <string_view>

#include "drivers/fci/fci_uri.hpp"
#ifdef HIL_HAVE_FRANKA
#include "drivers/fci/franka_api.hpp"
#endif
#ifdef HIL_HAVE_SGCORE
#include "drivers/senseglove/sgcore_api.hpp"
#endif
#include "drivers/monotonic_clock.hpp"
#include "drivers/optional_drivers.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/senseglove/senseglove_uri.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "drivers/svh/svh_emulator.hpp"
#include "drivers/svh/svh_hand.hpp"
#include "drivers/svh/svh_uri.hpp"
#include "hil/bench/arm_bench.hpp"
#include "hil/bench/arm_bench_math.hpp"
#include "hil/bench/glove_bench.hpp"
#include "hil/util/text.hpp"

namespace hil::bench {

namespace {

using controllers::TimeNs;

using drivers::monotonicNs;
using drivers::sleepUntilNs;

using util::fixedNumber;

using Running = RunningStats;

}  // namespace

// ---------------------------------------------------------------------------------------------
// F/T

int benchFt(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err) {
  const drivers::rdt::UriParse parsed = drivers::rdt::parseUri(uri);
  if (!parsed.ok) {
    err << "hil: bench: " << parsed.error << '\n';
    return 2;
  }
  if (!(o.duration_s > 0.0) || o.duration_s > 3600.0) {
    err << "hil: bench: --duration must be in (0, 3600] s\n";
    return 2;
  }
  std::unique_ptr<drivers::rdt::RdtEmulator> emulator;
  std::string device_uri = uri;
  if (o.emulator) {
    drivers::rdt::RdtEmulatorConfig ec;
    ec.rate_hz = parsed.endpoint.rate_hz.value_or(500);
    ec.scaling = parsed.endpoint.scaling;
    ec.S_F_constant = o.emulator_wrench;
    ec.force_noise_std = o.emulator_force_noise;
    ec.torque_noise_std = o.emulator_torque_noise;
    ec.seed = o.emulator_seed;
    emulator = std::make_unique<drivers::rdt::RdtEmulator>(ec);
    // Same scheme and query, the emulator's address.
    const std::size_t scheme_end = uri.find("://") + 3;
    const std::size_t query = uri.find('?', scheme_end);
    device_uri = uri.substr(0, scheme_end) + "127.0.0.1:" + std::to_string(emulator->port()) +
                 (query == std::string::npos ? std::string() : uri.substr(query));
  }
  out << "bench " << device_uri << '\n';
  out << "device F/T sensor over RDT ("
      << (parsed.endpoint.flavor == drivers::rdt::Flavor::kHexE ? "OnRobot HEX-E" : "ATI Net F/T")
      << ")" << (o.emulator ? ", emulator on loopback" : "") << '\n';
  if (o.emulator) {
    out << "emulator wrench";
    for (const double v : o.emulator_wrench) out << ' ' << fixedNumber(v, 6);
    out << " noise " << fixedNumber(o.emulator_force_noise, 6) << ' '
        << fixedNumber(o.emulator_torque_noise, 6) << '\n';
  }
  drivers::RdtFtSensorConfig c;
  c.uri = device_uri;
  drivers::RdtFtSensor sensor("bench/ft", c);
  try {
    sensor.configure();
    sensor.activate();
  } catch (const std::exception& e) {
    err << "hil: bench: " << device_uri << ": " << e.what() << '\n';
    return 2;
  }
  std::array<Running, 6> axis{};
  Running interval_ms;
  std::uint64_t not_ok = 0;
  std::uint64_t samples = 0;
  bool have_last = false;
  std::uint32_t last_sequence = 0;
  TimeNs t_first = 0;
  TimeNs t_last = 0;
  const std::uint64_t received0 = sensor.counters().received;
  const TimeNs t0 = monotonicNs();
  const TimeNs t_end = t0 + static_cast<TimeNs>(o.duration_s * 1e9);
  constexpr TimeNs kPoll = 200'000;  // [ns]: 10 polls per 500 Hz sample
  drivers::WrenchSample s;
  for (TimeNs t = t0; t < t_end; t += kPoll) {
    sleepUntilNs(t);
    const drivers::Status status = sensor.read(monotonicNs(), s);
    if (!status.ok()) {
      ++not_ok;
      continue;
    }
    if (have_last && s.sequence == last_sequence) continue;
    const TimeNs arrived = s.time;
    if (have_last) interval_ms.add(static_cast<double>(arrived - t_last) * 1e-6);
    if (!have_last) t_first = arrived;
    have_last = true;
    last_sequence = s.sequence;
    t_last = arrived;
    ++samples;
    for (std::size_t k = 0; k < 6; ++k) axis[k].add(s.S_F[k]);
  }
  const TimeNs t_stop = monotonicNs();
  const drivers::RdtCounters counters = sensor.counters();
  sensor.deactivate();
  sensor.shutdown();
  // The rate is the records the driver received (every one is counted, even two that arrive
  // between two polls, of which read() keeps the newest) per second of the run.
  const double run_s = static_cast<double>(t_stop - t0) * 1e-9;
  const double rate = run_s > 0 ? static_cast<double>(counters.received - received0) / run_s : 0.0;
  (void)t_first;
  out << "duration_s " << fixedNumber(run_s, 3) << '\n';
  out << "samples " << samples
      << " (distinct records seen by the 200 us polls; statistics below)\n";
  out << "rate_hz " << fixedNumber(rate, 2) << '\n';
  out << "interval_ms mean " << fixedNumber(interval_ms.mean, 4) << " jitter "
      << fixedNumber(interval_ms.stddev(), 4) << " max "
      << fixedNumber(interval_ms.n > 0 ? interval_ms.max : 0.0, 4) << '\n';
  out << "counters received " << counters.received << " gaps " << counters.gaps << " lost "
      << counters.lost << " stale " << counters.stale << " malformed " << counters.malformed
      << " status_errors " << counters.status_errors << '\n';
  constexpr std::array<const char*, 6> kAxis{"Fx", "Fy", "Fz", "Tx", "Ty", "Tz"};
  for (std::size_t k = 0; k < 6; ++k) {
    out << "axis " << kAxis[k] << " mean " << fixedNumber(axis[k].mean, 6) << " std "
        << fixedNumber(axis[k].stddev(), 6) << (k < 3 ? " N" : " Nm") << '\n';
  }
  out << "not_ok_reads " << not_ok << '\n';
  // Reads before the first record are expected to be Ok (activate waited for it); any non-Ok
  // read is a disconnect or a status fault during the run.
  const bool ok = samples >= 2 && not_ok == 0;
  out << "result " << (ok ? "ok" : "FAIL") << '\n';
  if (!ok)
    err << "hil: bench: " << device_uri << ": "
        << (samples < 2 ? "no data" : "non-Ok reads during the run") << '\n';
  return ok ? 0 : 1;
}

// ---------------------------------------------------------------------------------------------
// Hands

namespace {

int runHandRoutine(drivers::Hand& hand, const std::string& device_uri, const BenchOptions& o,
                   std::ostream& out, std::ostream& err) {
  const TimeNs t_config = monotonicNs();
  try {
    hand.configure();
  } catch (const std::exception& e) {
    err << "hil: bench: " << device_uri << ": " << e.what() << '\n';
    return 2;
  }
  out << "homed_s " << fixedNumber(static_cast<double>(monotonicNs() - t_config) * 1e-9, 3) << '\n';
  try {
    hand.activate();
  } catch (const std::exception& e) {
    err << "hil: bench: " << device_uri << ": " << e.what() << '\n';
    return 2;
  }
  const std::size_t n = hand.channelCount();
  controllers::HandState state;
  if (!hand.read(monotonicNs(), state).ok()) {
    err << "hil: bench: " << device_uri << ": no state after activation\n";
    return 1;
  }
  controllers::HandCommand cmd;
  for (std::size_t i = 0; i < n; ++i) {
    cmd.position_d[i] = std::clamp(state.position[i], 0.0, hand.channel(i).position_max);
  }
  out << "channels " << n << '\n';
  // The top move stops 1 % short of position_max: the SVH's URDF upper limits (what channel()
  // reports) exceed its soft ranges by up to 0.5 %, and its driver saturates there.
  constexpr std::array<double, 3> kFractions{0.5, 0.99, 0.0};
  constexpr int kSettledCycles = 20;
  constexpr TimeNs kCycle = 1'000'000;  // [ns]
  const TimeNs move_timeout = static_cast<TimeNs>(o.hand_move_timeout_s * 1e9);
  bool all_ok = true;
  std::uint64_t not_ok = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const drivers::HandChannelInfo info = hand.channel(i);
    int reached = 0;
    double worst_settle_s = 0.0;
    double worst_error = 0.0;
    double peak_current = 0.0;
    Running mean_current;
    for (const double f : kFractions) {
      cmd.position_d[i] = f * info.position_max;
      const TimeNs t0 = monotonicNs();
      TimeNs t = t0;
      int streak = 0;
      TimeNs streak_start = 0;
      bool done = false;
      while (t - t0 <= move_timeout) {
        const drivers::Status w = hand.write(monotonicNs(), cmd);
        const drivers::Status r = hand.read(monotonicNs(), state);
        not_ok += !(w.ok() && r.ok());
        const double error = std::fabs(state.position[i] - cmd.position_d[i]);
        const double current = std::fabs(state.current[i]);
        peak_current = std::max(peak_current, current);
        if (streak == 0) mean_current.add(current);  // while moving
        if (error <= o.hand_tolerance_rad) {
          if (streak++ == 0) streak_start = monotonicNs();
          if (streak >= kSettledCycles) {
            done = true;
            break;
          }
        } else {
          streak = 0;
        }
        t += kCycle;
        sleepUntilNs(t);
      }
      const double final_error = std::fabs(state.position[i] - cmd.position_d[i]);
      worst_error = std::max(worst_error, final_error);
      if (done) {
        ++reached;
        worst_settle_s = std::max(worst_settle_s, static_cast<double>(streak_start - t0) * 1e-9);
      }
    }
    const bool ok = reached == static_cast<int>(kFractions.size());
    all_ok = all_ok && ok;
    out << "channel " << i << ' ' << info.name << " range_rad " << fixedNumber(info.position_max, 4)
        << " limit_A " << fixedNumber(info.current_limit, 3) << " reached " << reached << '/'
        << kFractions.size() << " settle_s_max " << fixedNumber(worst_settle_s, 3)
        << " error_rad_max " << fixedNumber(worst_error, 6) << " peak_current_A "
        << fixedNumber(peak_current, 4) << " mean_current_A " << fixedNumber(mean_current.mean, 4)
        << '\n';
  }
  out << "not_ok_cycles " << not_ok << '\n';
  hand.deactivate();
  hand.shutdown();
  const bool ok = all_ok && not_ok == 0;
  out << "result " << (ok ? "ok" : "FAIL") << '\n';
  if (!ok)
    err << "hil: bench: " << device_uri << ": "
        << (all_ok ? "non-Ok cycles during the run" : "a move was not reached") << '\n';
  return ok ? 0 : 1;
}

}  // namespace

int benchSvh(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err) {
  const drivers::svh::SvhUriParse parsed = drivers::svh::parseSvhUri(uri);
  if (!parsed.ok) {
    err << "hil: bench: " << parsed.error << '\n';
    return 2;
  }
  std::unique_ptr<drivers::svh::SvhEmulator> emulator;
  std::string device_uri = uri;
  if (o.emulator) {
    emulator = std::make_unique<drivers::svh::SvhEmulator>();
    device_uri = "svh://" + emulator->slavePath();
  }
  out << "bench " << device_uri << '\n';
  out << "device Schunk SVH over serial" << (o.emulator ? ", emulator on a pty" : "") << '\n';
  drivers::SvhHandConfig c;
  c.uri = device_uri;
  drivers::SvhHand hand("bench/svh", c);
  return runHandRoutine(hand, device_uri, o, out, err);
}

int benchSmp(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err) {
  const drivers::smp::HandUriParse parsed =
      drivers::smp::parseHandUri(uri, drivers::smp::kSihChannels);
  if (!parsed.ok) {
    err << "hil: bench: " << parsed.error << '\n';
    return 2;
  }
  std::unique_ptr<drivers::smp::SmpEmulator> emulator;
  drivers::SmpHandConfig c;
  c.uri = uri;
  if (o.emulator) {
    drivers::smp::SmpEmulatorConfig ec;
    ec.first_module = parsed.uri.first_module;
    ec.modules = drivers::smp::kSihChannels;
    emulator = std::make_unique<drivers::smp::SmpEmulator>(std::move(ec));
    c.transport_fd = emulator->takeHostFd();
  }
  out << "bench " << uri << '\n';
  const bool unix_socket = parsed.uri.transport == drivers::smp::HandUri::Transport::kUnix;
  out << "device Schunk SMP modules over " << (unix_socket ? "CAN frames on a Unix socket" : "CAN")
      << " (SIH, modules " << int{parsed.uri.first_module} << ".."
      << int{parsed.uri.first_module} + static_cast<int>(drivers::smp::kSihChannels) - 1 << ")"
      << (o.emulator ? ", emulator on a socket pair" : "") << '\n';
  drivers::SmpHand hand("bench/smp", c);
  return runHandRoutine(hand, uri, o, out, err);
}

// ---------------------------------------------------------------------------------------------
// Arm

int benchArm(const std::string& uri, const BenchOptions& o, std::ostream& out, std::ostream& err) {
  const drivers::fci::FciUriParse parsed = drivers::fci::parseFciUri(uri);
  if (!parsed.ok) {
    err << "hil: bench: bad URI '" << uri << "': " << parsed.error << '\n';
    return 2;
  }
  if (!(o.duration_s > 0.0) || o.duration_s > 3600.0) {
    err << "hil: bench: --duration must be in (0, 3600] s\n";
    return 2;
  }
  const bool push = o.emulator_push_N != std::array<double, 3>{0.0, 0.0, 0.0};
  if (push && !(o.emulator && o.arm_move)) {
    err << "hil: bench: --emulator-push needs --emulator and --move (it pushes the simulated "
           "arm during the move)\n";
    return 2;
  }
  ArmBenchOptions ao;
  ao.duration_s = o.duration_s;
  ao.move = o.arm_move;
  if (!o.emulator) {
#ifdef HIL_HAVE_FRANKA
    // The real arm: FciArm is self-clocked, so the routine runs inside libfranka's loop and
    // needs no tick. Not exercised on the build machine (no libfranka there).
    drivers::fci::FciArm arm("bench/fci", drivers::fci::FciArmConfig{uri, std::nullopt});
    return runArmBench(arm, uri, ao, 0, {}, {}, out, err);
#else
    err << "hil: bench: " << uri << ": " << drivers::kFciNotBuilt << "; nothing was touched\n";
    return 2;
#endif
  }
  std::unique_ptr<sim::World> world;
  try {
    sim::WorldDescription d;
    d.source = o.emulator_arm_urdf;
    sim::AssemblyDescription a;
    a.urdf_path = o.emulator_arm_urdf;
    d.assemblies.push_back(a);
    world = std::make_unique<sim::World>(d);
  } catch (const std::exception& e) {
    err << "hil: bench: " << uri
        << ": the arm emulator needs its fixture (run from the source "
           "tree): "
        << e.what() << '\n';
    return 2;
  }
  sim::SimArm arm(*world, "bench/sim_arm", sim::SimArmConfig{});
  ao.device_description =
      "simulated Panda (SimArm in a Bullet world from " + o.emulator_arm_urdf +
      ", 1 kHz paced to the wall clock) standing in for " + parsed.endpoint.host +
      ": FCI's protocol is not emulated (that needs libfranka); same drivers::Arm interface and "
      "routine as the FCI driver";
  // The push acts on the hand, at the EE frame (where FCI's estimate puts the wrench).
  const sim::ArmInfo& info = world->armInfo(world->arm("panda_link0"));
  const sim::BodyId ee = world->body(info.scope + info.ee_link);
  const Eigen::Matrix3d R_WO = info.X_WO.linear();
  const sim::Vector3d f_W =
      R_WO * sim::Vector3d(o.emulator_push_N[0], o.emulator_push_N[1], o.emulator_push_N[2]);
  sim::World& w = *world;
  const ArmMoveHook hook = [&w, ee, f_W, push, at = o.emulator_push_at_s](double t_move_s) {
    if (push && t_move_s >= at) w.applyExternalForce(ee, f_W, w.pose(ee).translation());
  };
  if (push) {
    out << "emulator push_N " << fixedNumber(o.emulator_push_N[0], 3) << ' '
        << fixedNumber(o.emulator_push_N[1], 3) << ' ' << fixedNumber(o.emulator_push_N[2], 3)
        << " from_s " << fixedNumber(o.emulator_push_at_s, 3) << " into the move\n";
  }
  // Bench-clocked: one world step per cycle, paced on absolute 1 ms deadlines, as a real
  // arm's stream would arrive.
  TimeNs deadline = drivers::monotonicNs();
  const ArmTick tick = [&w, &deadline] {
    w.step();
    deadline += sim::kStepNs;
    drivers::sleepUntilNs(deadline);
    return w.time();
  };
  return runArmBench(arm, uri, ao, w.time(), tick, hook, out, err);
}

// ---------------------------------------------------------------------------------------------
// Glove

int benchGlove(const std::string& uri, const BenchOptions& o, std::ostream& out,
               std::ostream& err) {
  const drivers::senseglove::GloveUriParse parsed = drivers::senseglove::parseGloveUri(uri);
  if (!parsed.ok) {
    err << "hil: bench: " << parsed.error << '\n';
    return 2;
  }
  if (o.emulator) {
    err << "hil: bench: " << uri
        << ": no emulator for the SenseGlove (SGCore's wire is closed); the glove routine is "
           "tested over the driver built against the SGCore stand-in (README, 'What is tested "
           "where')\n";
    return 2;
  }
  GloveBenchOptions go;
  go.duration_s = o.duration_s;
  go.brakes = o.glove_brakes;
#ifdef HIL_HAVE_SGCORE
  // Not exercised on the build machine (no SGCore there); the routine and the driver are, over
  // the SGCore stand-in (tests/senseglove_bench_test.cpp).
  go.device_description = std::string("SenseGlove DK1 over SGCore (") +
                          (parsed.endpoint.right_handed ? "right" : "left") + " hand)";
  drivers::senseglove::SenseGloveConfig c;
  c.uri = uri;
  try {
    drivers::senseglove::SenseGloveDriver glove("bench/glove", c);
    return runGloveBench(glove, uri, go, out, err);
  } catch (const std::exception& e) {
    err << "hil: bench: " << uri << ": " << e.what() << '\n';
    return 2;
  }
#else
  (void)out;
  err << "hil: bench: " << uri << ": " << drivers::kSenseGloveNotBuilt << "; nothing was touched\n";
  return 2;
#endif
}

}  // namespace hil::bench
