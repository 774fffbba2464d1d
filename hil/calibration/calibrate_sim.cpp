#include "hil/calibration/calibrate_sim.hpp"

#include <memory>
#include <stdexcept>

#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/world.hpp"
#include "hil/calibration/calibration_runner.hpp"
#include "hil/calibration/ft_calibration_routine.hpp"

namespace hil::calibration {

SimCalibrationRun calibrateSimulatedSensor(const SimCalibrationOptions& options) {
  sim::WorldDescription description;
  description.source = options.urdf_path;
  sim::AssemblyDescription assembly;
  assembly.urdf_path = options.urdf_path;
  description.assemblies.push_back(assembly);
  sim::World world(description);

  const std::string prefix = options.arm_base_link.substr(
      0, options.arm_base_link.size() - std::string("panda_link0").size());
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
      std::make_shared<const controllers::ArmModel>(controllers::ArmModel::fromFile(
          options.urdf_path, options.arm_base_link, prefix + "ft_sensor_frame")),
      prefix + "ft_sensor_frame");
  const CalibrationRun result = runCalibration(
      arm, ft, routine, world.time(),
      [&world] {
        world.step();
        return world.time();
      },
      options.timeout_s);
  SimCalibrationRun run;
  run.result = result.result;
  run.poses = result.poses;
  run.simulated_s = result.duration_s;
  return run;
}

}  // namespace hil::calibration
