#include "hil/cli/calibrate_command.hpp"

#include <exception>
#include <filesystem>
#include <memory>
#include <ostream>

#include <unistd.h>

#include "controllers/arm_model.hpp"
#include "drivers/monotonic_clock.hpp"
#include "hil/calibration/calibrate_sim.hpp"
#include "hil/calibration/calibration_file.hpp"
#include "hil/calibration/calibration_runner.hpp"
#include "hil/calibration/ft_calibration_routine.hpp"
#include "hil/devices/registry.hpp"

namespace hil::cli {

namespace {

using devices::DeviceKind;

void written(const calibration::CalibrationFile& file, const std::string& path, double seconds,
             const char* clock, std::ostream& out) {
  calibration::writeCalibrationFile(path, file);
  out << calibration::calibrationFileText(file) << "# " << file.poses << " poses in " << seconds
      << " s of " << clock << "; written to " << path << '\n';
}

/// The entry of `uri` if it is a device of `kind` that this build can drive; else a message.
const devices::DeviceEntry* realEntry(const std::string& uri, DeviceKind kind, const char* role,
                                      std::ostream& err) {
  const devices::DeviceEntry* e = devices::findDeviceForUri(uri);
  if (!e || e->kind != kind) {
    err << "hil: calibrate-ft: " << uri << ": unknown " << role << " URI (expected "
        << devices::schemeList(&kind) << ")\n";
    return nullptr;
  }
  if (const std::string why = e->validate(uri); !why.empty()) {
    err << "hil: calibrate-ft: " << why << '\n';
    return nullptr;
  }
  if (!e->built) {
    err << "hil: calibrate-ft: " << uri << ": " << e->not_built << '\n';
    return nullptr;
  }
  return e;
}

int calibrateReal(const CalibrateFtOptions& o, std::ostream& out, std::ostream& err) {
  if (o.arm == "sim" || o.ft == "sim") {
    err << "hil: calibrate-ft: "
        << (o.arm == "sim" ? "a real sensor (" + o.ft +
                                 ") needs the real arm it is mounted on; --arm sim drives a "
                                 "simulated one"
                           : "a real arm (" + o.arm +
                                 ") needs the real sensor on its wrist; --ft sim is a simulated "
                                 "one")
        << '\n';
    return 2;
  }
  const devices::DeviceEntry* arm_entry = realEntry(o.arm, DeviceKind::kArm, "arm", err);
  const devices::DeviceEntry* ft_entry = realEntry(o.ft, DeviceKind::kFt, "F/T sensor", err);
  if (!arm_entry || !ft_entry) return 2;
  const std::string prefix =
      o.arm_base_link.size() >= std::string("panda_link0").size()
          ? o.arm_base_link.substr(0, o.arm_base_link.size() - std::string("panda_link0").size())
          : "";
  std::shared_ptr<const controllers::ArmModel> model;
  try {
    model = std::make_shared<const controllers::ArmModel>(
        controllers::ArmModel::fromFile(o.urdf_path, o.arm_base_link, prefix + "ft_sensor_frame"));
  } catch (const std::exception& e) {
    err << "hil: calibrate-ft: " << o.urdf_path << ": " << e.what() << '\n';
    return 2;
  }
  devices::DeviceContext arm_context;
  arm_context.name = "calibrate-ft/arm";
  arm_context.uri = o.arm;
  arm_context.what = "hil calibrate-ft: --arm " + o.arm;
  devices::DeviceContext ft_context = arm_context;
  ft_context.name = "calibrate-ft/ft";
  ft_context.uri = o.ft;
  ft_context.what = "hil calibrate-ft: --ft " + o.ft;
  devices::DeviceInstance arm_device, ft_device;
  try {
    arm_device = arm_entry->make_real(arm_context);
    ft_device = ft_entry->make_real(ft_context);
    arm_device.arm->configure();
    ft_device.ft->configure();
  } catch (const std::exception& e) {
    err << "hil: calibrate-ft: " << e.what() << '\n';
    return 2;
  }
  drivers::Arm& arm = *arm_device.arm;
  drivers::FtSensor& ft = *ft_device.ft;
  try {
    calibration::FtCalibrationRoutine routine(model, prefix + "ft_sensor_frame", o.routine);
    ft.activate();
    arm.activate();
    calibration::CalibrationRun run;
    if (arm.clocking() == drivers::Clocking::kSelf) {
      run = calibration::runCalibrationSelfClocked(arm, ft, routine, o.timeout_s);
    } else {
      drivers::TimeNs deadline = drivers::monotonicNs();
      run = calibration::runCalibration(
          arm, ft, routine, deadline,
          [&deadline] {
            deadline += 1'000'000;
            drivers::sleepUntilNs(deadline);
            return drivers::monotonicNs();
          },
          o.timeout_s);
    }
    arm.deactivate();
    ft.deactivate();
    arm.shutdown();
    ft.shutdown();
    written({o.sensor_name.empty() ? o.ft : o.sensor_name, run.result, run.poses}, o.out,
            run.duration_s, "the arm's time", out);
    return 0;
  } catch (const std::exception& e) {
    err << "hil: calibrate-ft: " << e.what() << '\n';
    arm.shutdown();
    ft.shutdown();
    return 1;
  }
}

}  // namespace

int calibrateFtCommand(const CalibrateFtOptions& o, std::ostream& out, std::ostream& err) {
  // Where the file goes is checked before anything moves: a procedure of minutes on a real arm
  // should not end in "cannot write".
  const std::filesystem::path dir = std::filesystem::path(o.out).parent_path();
  const std::filesystem::path where = dir.empty() ? "." : dir;
  if (!std::filesystem::is_directory(where) || ::access(where.c_str(), W_OK) != 0) {
    err << "hil: calibrate-ft: cannot write " << o.out << ": " << where.string()
        << " is not a writable directory\n";
    return 2;
  }
  if (o.arm != "sim" || o.ft != "sim") return calibrateReal(o, out, err);
  try {
    calibration::SimCalibrationOptions sim;
    sim.urdf_path = o.urdf_path;
    sim.arm_base_link = o.arm_base_link;
    sim.sensor_bias = o.sim_bias;
    sim.seed = o.seed;
    sim.timeout_s = o.timeout_s;
    const calibration::SimCalibrationRun run = calibration::calibrateSimulatedSensor(sim);
    written({o.sensor_name.empty() ? "sim/ft" : o.sensor_name, run.result, run.poses, true}, o.out,
            run.simulated_s, "simulated time", out);
    return 0;
  } catch (const std::exception& e) {
    err << "hil: calibrate-ft: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace hil::cli
