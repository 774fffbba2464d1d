// libFuzzer target over the F/T calibration file reader (parseCalibrationFile,
// hil/calibration/calibration_file.hpp) from a memory buffer. Build and run: tests/fuzz/README.md.
//
// Checks beyond "no crash, no out-of-bounds access, no UB" (ASan/UBSan report those):
//   - the only exception is CalibrationFileError, its message "fuzz.yaml:LINE:COLUMN: what"
//     (the header's promise; the scenario parser quotes it);
//   - an accepted file holds finite numbers only, a mass >= 0 and a pose count >= 0;
//   - what `hil calibrate-ft` would write for it (calibrationFileText) reads back as the same
//     file: the same sensor name ("unnamed" for none), measured_on and pose count, and every
//     number within the writer's 9 significant digits.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "hil/calibration/calibration_file.hpp"
#include "tests/fuzz/fuzz_checks.hpp"

namespace cal = hil::calibration;

using hil::fuzz::check;

namespace {

/// Equal to 9 significant digits (the writer's precision), 1e-300 absolute for zeros.
bool near(double a, double b) { return std::abs(a - b) <= 1e-8 * std::abs(a) + 1e-300; }

bool near(const hil::controllers::Vector3d& a, const hil::controllers::Vector3d& b) {
  return near(a.x(), b.x()) && near(a.y(), b.y()) && near(a.z(), b.z());
}

void checkFinite(const cal::CalibrationFile& f) {
  const auto& c = f.result.calibration;
  check(c.force_bias.allFinite() && c.torque_bias.allFinite() && c.com_S.allFinite());
  check(std::isfinite(c.mass) && c.mass >= 0.0);
  check(f.poses >= 0);
  for (const double r : {f.result.rms_force_residual, f.result.rms_torque_residual,
                         f.result.max_force_residual, f.result.max_torque_residual}) {
    check(std::isfinite(r));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  cal::CalibrationFile file;
  try {
    file = cal::parseCalibrationFile(text, "fuzz.yaml");
  } catch (const cal::CalibrationFileError& e) {
    hil::fuzz::checkPositionedMessage(e.what(), "fuzz.yaml", false);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "unexpected exception: %s\n", e.what());
    std::abort();
  }
  checkFinite(file);

  const std::string written = cal::calibrationFileText(file);
  cal::CalibrationFile again;
  try {
    again = cal::parseCalibrationFile(written, "written.yaml");
  } catch (...) {
    std::abort();  // the writer wrote something its own reader refuses
  }
  checkFinite(again);
  check(again.sensor == (file.sensor.empty() ? "unnamed" : file.sensor));
  check(again.simulated == file.simulated);
  check(again.poses == file.poses);
  const auto& a = file.result;
  const auto& b = again.result;
  check(near(a.calibration.force_bias, b.calibration.force_bias));
  check(near(a.calibration.torque_bias, b.calibration.torque_bias));
  check(near(a.calibration.com_S, b.calibration.com_S));
  check(near(a.calibration.mass, b.calibration.mass));
  check(near(a.rms_force_residual, b.rms_force_residual));
  check(near(a.rms_torque_residual, b.rms_torque_residual));
  check(near(a.max_force_residual, b.max_force_residual));
  check(near(a.max_torque_residual, b.max_torque_residual));
  return 0;
}
