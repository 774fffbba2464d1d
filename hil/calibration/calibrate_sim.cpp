#include "hil/calibration/calibrate_sim.hpp"

#include <stdexcept>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/world.hpp"
#include "controllers/pose_math.hpp"
#include "hil/calibration/ft_calibration_routine.hpp"

namespace hil::calibration {

SimCalibrationRun calibrateSimulatedSensor(const SimCalibrationOptions& options) {
  sim::WorldDescription description;
  description.source = options.urdf_path;
  sim::AssemblyDescription assembly;
  assembly.urdf_path = options.urdf_path;
  description.assemblies.push_back(assembly);
  sim::World world(description);

  const std::string prefix =
      options.arm_base_link.substr(0, options.arm_base_link.size() - std::string("panda_link0").size());
  sim::SimArmConfig arm_config;
  arm_config.base_link = options.arm_base_link;
  sim::SimArm arm(world, "sim/arm", arm_config);
  sim::SimFtSensorConfig ft_config;
  ft_config.arm_base_link = options.arm_base_link;
  ft_config.bias = options.sensor_bias;
  ft_config.seed = options.seed;
  sim::SimFtSensor ft(world, "sim/ft", ft_config);
  arm.configure();
  ft.configure();
  arm.activate();
  ft.activate();

  FtCalibrationRoutine routine(
      controllers::ArmModel::fromFile(options.urdf_path, options.arm_base_link,
                                      prefix + "ft_sensor_frame"),
      prefix + "ft_sensor_frame");
  controllers::ArmState state;
  controllers::WrenchSample sample;
  std::uint32_t last_sequence = 0;
  bool have_sample = false;
  const auto limit = static_cast<controllers::TimeNs>(options.timeout_s * 1e9);
  while (!routine.done()) {
    const controllers::TimeNs now = world.time();
    if (now > limit) {
      throw std::runtime_error("calibrate-ft: the procedure did not finish within " +
                               std::to_string(options.timeout_s) + " s of simulated time (pose " +
                               std::to_string(routine.poseIndex() + 1) + ")");
    }
    if (const drivers::Status s = arm.read(now, state); !s.ok()) {
      throw std::runtime_error(std::string("calibrate-ft: arm: ") + s.reason);
    }
    bool is_new = false;
    if (ft.read(now, sample).ok()) {
      is_new = !have_sample || sample.sequence != last_sequence;
      have_sample = true;
      last_sequence = sample.sequence;
    }
    controllers::ArmCommand command = routine.step(state, sample, is_new && have_sample);
    // libfranka's control() rate-limits torques before sending (limit_rate = true); the bench
    // does the same for the simulated arm, so the routine sees what it would on the robot.
    const controllers::Vector7d tau_limited = controllers::limitTorqueRate(
        controllers::toVector(command.tau_J), controllers::toVector(state.tau_J_d), sim::kStepS);
    command.tau_J = controllers::toArray(tau_limited);
    if (const drivers::Status s = arm.write(now, command); !s.ok()) {
      throw std::runtime_error(std::string("calibrate-ft: arm refused the command: ") + s.reason);
    }
    world.step();
  }
  SimCalibrationRun run;
  run.result = controllers::calibrateFt(routine.samples());
  run.poses = static_cast<int>(routine.samples().size());
  run.simulated_s = controllers::toSeconds(world.time());
  return run;
}

}  // namespace hil::calibration
