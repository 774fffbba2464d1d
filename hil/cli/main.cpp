// The hil command. Subcommands are added as the bench grows (SCENARIOS.md is the contract);
// exit codes: 0 success, 1 a check failed, 2 bad input (message on stderr, nothing run).
#include <CLI/CLI.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "hil/bench/bench.hpp"
#include "hil/cli/calibrate_command.hpp"
#include "hil/cli/commands.hpp"
#include "hil/cli/emulate_command.hpp"
#include "hil/cli/inspect.hpp"
#include "hil/cli/reach_command.hpp"
#include "hil/cli/run_command.hpp"
#include "hil/cli/station_command.hpp"
#include "hil/devices/registry.hpp"
#include "hil/version.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "hil: hardware-in-the-loop bench for bimanual force-feedback telemanipulation.\n"
      "Runs the paper's controllers against Bullet-simulated or real devices.",
      "hil"};
  app.set_version_flag("--version", std::string("hil ") + HIL_VERSION_STRING);
  app.require_subcommand(1);

  std::vector<std::string> inspect_files;
  std::string inspect_base;
  std::string inspect_tip;
  auto* inspect = app.add_subcommand(
      "inspect",
      "Load URDF fixtures, build the model of every arm in them and print its mounting, limits "
      "and the model at the Panda's ready pose (checks that fixtures and models agree).");
  inspect->add_option("files", inspect_files, "URDF files")->required();
  inspect->add_option("--base", inspect_base,
                      "base link of the chain (default: every *panda_link0)");
  inspect->add_option("--tip", inspect_tip,
                      "tip link of the chain (default: *hand_frame, else *panda_link8)");

  hil::cli::RunCommandOptions run_opts;
  std::string run_realtime;
  std::uint64_t run_seed = 0;
  bool run_progress = isatty(STDERR_FILENO) != 0;
  auto* run_cmd = app.add_subcommand(
      "run",
      "Run scenarios (a folder: every *.yaml below it) against simulated or real devices. "
      "Exit 0: every criterion passed; 1: some failed; 2: bad input, nothing run.");
  run_cmd->add_option("paths", run_opts.paths, "scenario files or folders")->required();
  run_cmd->add_option("--junit", run_opts.junit,
                      "write JUnit XML (a suite per scenario, a case per criterion)");
  run_cmd->add_option("--json", run_opts.json, "write the same as JSON, with the figures");
  run_cmd->add_option("--record", run_opts.record_dir, "write every signal to DIR/<scenario>.mcap");
  run_cmd
      ->add_option("--scene-rate", run_opts.scene_rate_hz,
                   "with --record: the scene for Foxglove's 3D panel (links' and objects' poses, "
                   "contacts; the URDFs attached) at HZ, a whole number of 1 ms ticks apart "
                   "(default 50; 0: signals only)")
      ->check(CLI::Range(0.0, 1000.0));
  run_cmd->add_option("--report", run_opts.report_dir,
                      "write an HTML report: DIR/<scenario>.html and DIR/index.html");
  run_cmd
      ->add_option("--realtime", run_realtime,
                   "pace to the wall clock (FACTOR simulated s per wall s, default 1)")
      ->expected(0, 1);
  run_cmd->add_option("--jobs", run_opts.jobs, "scenarios run in parallel processes (default 1)");
  run_cmd->add_option("--shard", run_opts.shard,
                      "run only shard K of N of the runs: the files, or with --seeds the file x "
                      "seed pairs (K/N, from 1)");
  auto* seed_opt = run_cmd->add_option("--seed", run_seed, "replace every scenario's seed");
  std::string run_seeds;
  auto* seeds_opt =
      run_cmd->add_option("--seeds", run_seeds,
                          "run every scenario once per seed, replacing its own: N, A-B or a list "
                          "(1-3,7); two or more seeds name runs and files with the seed");
  run_cmd->add_flag("--progress,!--no-progress", run_progress,
                    "a progress line per scenario on stderr (default: when it is a terminal)");
  const std::string emulate_help =
      "real-device URIs (" + hil::devices::schemeList(nullptr, true) +
      ") run against in-process wire emulators backed by the simulated devices; the real "
      "drivers talk to them over their real wire (loopback UDP, a socket pair)";
  run_cmd->add_flag("--emulate", run_opts.emulate, emulate_help);
  std::string run_rt;
  run_cmd
      ->add_option("--rt", run_rt,
                   "real-time runs: lock memory, SCHED_FIFO for the loop threads (and CPUs with "
                   "--rt-cpus); without permission a warning, or exit 2 with --rt=enforce")
      ->expected(0, 1);
  run_cmd->add_option("--rt-priority", run_opts.rt.priority,
                      "SCHED_FIFO priority of the arm loops, 1..99 (world loop: one less; "
                      "default 80)");
  run_cmd
      ->add_option("--rt-cpus", run_opts.rt.cpus,
                   "CPUs for the loops, in order world, arm loops (cycled)")
      ->delimiter(',');

  // ---- bench: one device at a time (hil/bench/bench.hpp) ----
  std::string bench_uri;
  hil::bench::BenchOptions bench_opts;
  std::vector<double> bench_wrench;
  std::vector<double> bench_noise;
  using hil::devices::DeviceKind;
  const DeviceKind kFt = DeviceKind::kFt, kHand = DeviceKind::kHand, kArm = DeviceKind::kArm,
                   kGlove = DeviceKind::kGlove;
  auto* bench = app.add_subcommand(
      "bench",
      "Bench one device through its real driver: F/T (" + hil::devices::schemeList(&kFt) +
          ") streams and reports rate, jitter, bias and noise; hands (" +
          hil::devices::schemeList(&kHand) +
          ") home and move every channel through its range, reporting tracking and currents; "
          "arms (" +
          hil::devices::schemeList(&kArm) +
          ") stream the state read-only (rate, jitter, limit margins, tau_ext, mode, collision "
          "thresholds) and move only with --move; gloves (" +
          hil::devices::schemeList(&kGlove) +
          ") stream their angles (rate, jitter, per-finger ranges) and brake only with --brakes. "
          "Exit 0 ok, 1 a check failed, 2 bad input or the device cannot be configured.");
  bench->add_option("uri", bench_uri, "device URI")->required();
  bench->add_option("--duration", bench_opts.duration_s,
                    "F/T, arm, glove: seconds of streaming (default 5)");
  bench->add_flag("--emulator", bench_opts.emulator,
                  "start the device's wire emulator in-process and bench the driver against it "
                  "(loopback UDP, pty, socket pair; for CI)");
  bench
      ->add_option("--emulator-wrench", bench_wrench,
                   "F/T emulator: true wrench Fx Fy Fz Tx Ty Tz [N, Nm]")
      ->expected(6);
  bench
      ->add_option("--emulator-noise", bench_noise,
                   "F/T emulator: noise std dev, force [N] and torque [Nm]")
      ->expected(2);
  bench->add_option("--emulator-seed", bench_opts.emulator_seed, "F/T emulator: noise seed");
  bench->add_flag("--move", bench_opts.arm_move,
                  "arm: after the read-only stream, swing joint 7 by +-0.05 rad at <= 0.1 rad/s "
                  "under joint impedance (the only motion hil bench makes, and only on request)");
  bench->add_flag("--brakes", bench_opts.glove_brakes,
                  "glove: after the stream, engage each finger's brake in turn for 0.5 s (the "
                  "only thing hil bench commands a glove to do, and only on request)");
  std::vector<double> bench_push;
  bench
      ->add_option("--emulator-push", bench_push,
                   "arm emulator: push the hand with Fx Fy Fz [N, base frame] from 1 s into the "
                   "move (shows the move stopping on a reflex)")
      ->expected(3);
  bench->add_option("--emulator-urdf", bench_opts.emulator_arm_urdf,
                    "arm emulator: single-Panda URDF (default fixtures/urdf/panda_ft_hand.urdf)");
  // ---- end bench ----

  // ---- emulate: standalone device emulators (hil/devices/standalone.hpp) ----
  hil::cli::EmulateOptions emulate_opts;
  std::vector<double> emulate_bias;
  std::vector<double> emulate_noise;
  std::string servable;
  for (const hil::devices::DeviceEntry& e : hil::devices::deviceRegistry()) {
    if (e.serve) servable += (servable.empty() ? "" : ", ") + std::string(e.scheme) + "://";
  }
  auto* emulate = app.add_subcommand(
      "emulate",
      "Serve simulated devices (" + servable +
          ") behind their real wire protocol until SIGINT or SIGTERM, for `hil bench` or a "
          "scenario in another process: RDT over UDP at a loopback ADDR:PORT (port 0: an "
          "ephemeral one), the SVH on a new pseudo-terminal, SMP frames on a Unix socket at "
          "PATH, the Panda itself over FCI protocol 5 (libfranka 0.9) at a loopback ADDR "
          "(TCP port 1337). Each device's address is printed on stdout, one line each. The "
          "devices are mounted on a simulated Panda holding its start posture (off its brakes "
          "while an FCI motion runs), stepped at 1 kHz on the wall clock. Exit 0 when stopped, "
          "2 bad input.");
  emulate->add_option("uris", emulate_opts.uris, "device URIs to serve");
  emulate->add_option("--station", emulate_opts.host.station,
                      "serve every device of that station (avatar) from its part of --world, "
                      "each on its own arm behind its own protocol: arms over FCI (right "
                      "127.0.0.2, left 127.0.0.3), wrist sensors over RDT on those addresses, "
                      "the SVH on a pseudo-terminal, the SIH over SMP on a Unix socket; prints "
                      "a line 'stations: {...}' a scenario pastes to use them");
  emulate->add_flag("--rt", emulate_opts.rt,
                    "lock memory and run the 1 kHz loop SCHED_FIFO (a warning if not permitted)");
  emulate->add_option("--rt-priority", emulate_opts.rt_priority,
                      "with --rt: the loop's SCHED_FIFO priority, 1..99 (default 79: one below "
                      "hil run --rt's arm loops)");
  emulate->add_option("--smp-socket", emulate_opts.smp_socket_path,
                      "with --station: the SMP hand's socket path (default: in the temporary "
                      "directory)");
  emulate->add_option("--urdf", emulate_opts.host.urdf_path,
                      "single-arm URDF the devices are mounted on (default "
                      "fixtures/urdf/panda_ft_hand.urdf)");
  emulate->add_option("--world", emulate_opts.host.world_file,
                      "a world file (fixtures/worlds/*.yaml) instead of --urdf");
  emulate->add_option("--arm", emulate_opts.host.arm_base_link,
                      "the arm the devices are mounted on, by its base link (default: the "
                      "first arm; e.g. avatar/right_panda_link0)");
  emulate->add_option("--ft-bias", emulate_bias, "F/T sensors' bias: Fx Fy Fz Tx Ty Tz [N, Nm]")
      ->expected(6)
      ->allow_extra_args(false);  // the URIs may follow
  emulate
      ->add_option("--ft-noise", emulate_noise,
                   "F/T sensors' noise std dev, force [N] and torque [Nm] (default 0.05 0.002)")
      ->expected(2)
      ->allow_extra_args(false);
  emulate->add_option("--seed", emulate_opts.host.seed, "noise seed of the first device");
  // ---- end emulate ----

  std::vector<std::string> check_paths;
  auto* check = app.add_subcommand(
      "check",
      "Validate scenario files without running them (a folder: every *.yaml below it). Errors "
      "as file:line:column: message on stderr; exit 2 if any file is invalid.");
  check->add_option("paths", check_paths, "scenario files or folders")->required();

  std::string signals_file;
  bool signals_names_only = false;
  auto* signals = app.add_subcommand(
      "signals", "List the signals a scenario records: name, values, unit, rate, meaning.");
  signals->add_option("file", signals_file, "scenario file")->required();
  signals->add_flag("--names", signals_names_only, "print only the names, one a line");

  std::string keygen_file;
  auto* keygen = app.add_subcommand(
      "keygen",
      "Write a new pre-shared key for the link between the stations over UDP: 32 random bytes, "
      "mode 0600. Refuses an existing file. Exit 0 written, 2 refused.");
  keygen->add_option("file", keygen_file, "key file to create")->required();

  hil::cli::StationCommandOptions station_opts;
  double station_duration = 0.0;
  auto* station = app.add_subcommand(
      "station",
      "Run one station (operator or avatar) of the two-PC deployment in real time, its link to "
      "the other station over authenticated UDP, until SIGINT/SIGTERM or --duration; then a "
      "summary. The station file is a scenario file holding this station's devices and "
      "controller settings (README, \"hil station\"). Exit 0 ran and passed, 1 a criterion "
      "failed, 2 bad input.");
  station->add_option("role", station_opts.role, "operator or avatar")->required();
  station->add_option("file", station_opts.file, "station file")->required();
  station->add_option("--listen", station_opts.listen,
                      "ADDR:PORT to bind; answers whoever speaks first (loopback only)");
  station->add_option("--peer", station_opts.peer,
                      "ADDR:PORT of the other station, which listens (loopback only)");
  station->add_option("--key", station_opts.key_file, "pre-shared key file (hil keygen)")
      ->required();
  station->add_option("--record", station_opts.record_dir,
                      "write DIR/<scenario>-<role>.mcap with every signal");
  station->add_option("--json", station_opts.json, "write the result as JSON (as hil run's)");
  station->add_option("--duration", station_duration, "[s] stop after this long");
  // Hidden: what `hil run` gives the avatar station it starts for `link: {transport: udp}`.
  std::uint64_t station_seed = 0;
  std::int64_t station_start_at = 0;
  station->add_option("--seed", station_seed, "replaces the file's seed")->group("");
  station->add_option("--start-at", station_start_at, "CLOCK_MONOTONIC ns of t = 0")->group("");
  station->add_option("--result", station_opts.result_file, "binary result file")->group("");

  hil::cli::CalibrateFtOptions cal;
  std::vector<double> cal_bias;
  auto* calibrate = app.add_subcommand(
      "calibrate-ft",
      "Run the F/T calibration (20 static poses, 100 samples each; bias, mass and centre of mass "
      "by least squares) on the simulated arm and sensor, or on a real arm and the sensor on its "
      "wrist, and write a calibration file.");
  calibrate->add_option("--urdf", cal.urdf_path,
                        "arm with *ft_sensor_frame (default: panda_ft_hand); for real devices "
                        "the mounted arm's model");
  calibrate->add_option("--base", cal.arm_base_link, "the arm's base link");
  calibrate->add_option("--bias", cal_bias, "simulated sensor bias: Fx Fy Fz Tx Ty Tz [N, Nm]")
      ->expected(6);
  calibrate->add_option("--seed", cal.seed, "seed of the simulated sensor noise");
  calibrate->add_option("--sensor", cal.sensor_name,
                        "name written into the file (default: sim/ft, or the --ft URI)");
  calibrate->add_option("--out", cal.out, "calibration file to write")->required();
  calibrate->add_option(
      "--arm", cal.arm,
      "arm: sim (default) or a device URI (" + hil::devices::schemeList(&kArm) + ")");
  calibrate->add_option(
      "--ft", cal.ft,
      "F/T sensor: sim (default) or a device URI (" + hil::devices::schemeList(&kFt) + ")");

  hil::cli::ReachOptions reach_opts;
  auto* reach = app.add_subcommand(
      "reach",
      "The operator arm workspace analysis (paper, Table I): for a generated set of seated "
      "left-hand poses, how many each operator-arm mounting (initial, optimized) reaches by "
      "inverse kinematics within the joint limits, beside the paper's numbers.");
  reach->add_option("--poses", reach_opts.poses, "how many poses (default 2959, the paper's)");
  reach->add_option("--seed", reach_opts.seed, "seed of the pose set (default 1)");
  reach->add_option("--initial", reach_opts.initial_urdf, "URDF of the initial mounting");
  reach->add_option("--optimized", reach_opts.optimized_urdf, "URDF of the optimized mounting");
  reach
      ->add_option("--pose", reach_opts.pose,
                   "one pose instead: x y z [m] qx qy qz qw of the left palm centre")
      ->expected(7);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  try {
    if (*inspect)
      return hil::cli::inspectFixtures(inspect_files, inspect_base, inspect_tip, std::cout);
    if (*reach) return hil::cli::reachCommand(reach_opts, std::cout, std::cerr);
    if (*calibrate) {
      for (std::size_t i = 0; i < cal_bias.size() && i < 6; ++i) cal.sim_bias[i] = cal_bias[i];
      return hil::cli::calibrateFtCommand(cal, std::cout, std::cerr);
    }
    if (*run_cmd) {
      if (run_cmd->count("--realtime") > 0) {
        run_opts.realtime = run_realtime.empty() ? 1.0 : std::stod(run_realtime);
        if (!(run_opts.realtime > 0.0)) {
          std::cerr << "hil run: --realtime needs a factor > 0\n";
          return 2;
        }
      }
      if (run_cmd->count("--rt") > 0) {
        if (!run_rt.empty() && run_rt != "enforce") {
          std::cerr << "hil run: --rt takes no value or 'enforce', not '" << run_rt << "'\n";
          return 2;
        }
        run_opts.rt.enabled = true;
        run_opts.rt.enforce = run_rt == "enforce";
      }
      if (seed_opt->count() > 0) run_opts.seed = run_seed;
      if (seeds_opt->count() > 0) run_opts.seeds = run_seeds;
      run_opts.progress = run_progress;
      return hil::cli::runCommand(run_opts, std::cout, std::cerr);
    }
    if (*bench) {
      for (std::size_t i = 0; i < bench_wrench.size() && i < 6; ++i) {
        bench_opts.emulator_wrench[i] = bench_wrench[i];
      }
      for (std::size_t i = 0; i < bench_push.size() && i < 3; ++i) {
        bench_opts.emulator_push_N[i] = bench_push[i];
      }
      if (bench_noise.size() == 2) {
        bench_opts.emulator_force_noise = bench_noise[0];
        bench_opts.emulator_torque_noise = bench_noise[1];
      }
      return hil::devices::runDeviceBench(bench_uri, bench_opts, std::cout, std::cerr);
    }
    if (*emulate) {
      if (emulate->count("--urdf") > 0 && emulate->count("--world") > 0) {
        std::cerr << "hil emulate: --urdf and --world exclude each other (the devices go on one "
                     "arm of one world)\n";
        return 2;
      }
      for (std::size_t i = 0; i < emulate_bias.size() && i < 6; ++i) {
        emulate_opts.host.ft_bias[i] = emulate_bias[i];
      }
      if (emulate_noise.size() == 2) {
        if (!(emulate_noise[0] >= 0.0) || !(emulate_noise[1] >= 0.0)) {
          std::cerr << "hil emulate: --ft-noise needs two standard deviations >= 0\n";
          return 2;
        }
        emulate_opts.host.ft_force_noise = emulate_noise[0];
        emulate_opts.host.ft_torque_noise = emulate_noise[1];
      }
      return hil::cli::emulateCommand(emulate_opts, std::cout, std::cerr);
    }
    if (*check) return hil::cli::runCheck(check_paths, std::cout, std::cerr);
    if (*keygen) return hil::cli::runKeygen(keygen_file, std::cout, std::cerr);
    if (*station) {
      if (station->count("--duration") > 0) station_opts.duration = station_duration;
      if (station->count("--seed") > 0) station_opts.seed = station_seed;
      if (station->count("--start-at") > 0) station_opts.start_at = station_start_at;
      return hil::cli::stationCommand(station_opts, std::cout, std::cerr);
    }
    if (*signals) {
      return hil::cli::runSignals(signals_file, signals_names_only, std::cout, std::cerr);
    }
  } catch (const std::exception& e) {
    std::cerr << "hil: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
