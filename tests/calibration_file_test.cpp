// Calibration files: a written file reads back to the same numbers; mistakes name line and
// column (worked out by hand from the texts below).
#include "hil/calibration/calibration_file.hpp"

#include <gtest/gtest.h>

namespace hil::calibration {
namespace {

TEST(CalibrationFile, RoundTrips) {
  CalibrationFile f;
  f.sensor = "avatar/right/ft";
  f.poses = 20;
  f.result.calibration.force_bias << 1.25, -0.5, 3.0;
  f.result.calibration.torque_bias << 0.01, 0.02, -0.03;
  f.result.calibration.mass = 1.3471;
  f.result.calibration.com_S << 0.001, -0.002, 0.0853;
  f.result.rms_force_residual = 0.012;
  const CalibrationFile g = parseCalibrationFile(calibrationFileText(f), "x.yaml");
  EXPECT_EQ(g.sensor, "avatar/right/ft");
  EXPECT_EQ(g.poses, 20);
  EXPECT_NEAR((g.result.calibration.force_bias - f.result.calibration.force_bias).norm(), 0, 1e-9);
  EXPECT_NEAR((g.result.calibration.torque_bias - f.result.calibration.torque_bias).norm(), 0,
              1e-9);
  EXPECT_NEAR(g.result.calibration.mass, 1.3471, 1e-9);
  EXPECT_NEAR((g.result.calibration.com_S - f.result.calibration.com_S).norm(), 0, 1e-9);
  EXPECT_NEAR(g.result.rms_force_residual, 0.012, 1e-12);
}

std::string errorOf(const std::string& text) {
  try {
    (void)parseCalibrationFile(text, "cal.yaml");
  } catch (const CalibrationFileError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CalibrationFile, MistakesNameLineAndColumn) {
  const std::string good =
      "force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: 1\ncom: [0, 0, 0]\n";
  // Unknown key on line 5, column 1.
  EXPECT_EQ(errorOf(good + "masss: 2\n").rfind("cal.yaml:5:1: unknown key 'masss'", 0), 0u)
      << errorOf(good + "masss: 2\n");
  // A two-element com: the list starts at line 4, column 6.
  EXPECT_EQ(errorOf("force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: 1\ncom: [0, 0]\n"),
            "cal.yaml:4:6: com must be a list of 3 numbers");
  // A word where a number belongs: line 3, column 7.
  EXPECT_EQ(errorOf("force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: heavy\ncom: [0, 0, 0]\n"),
            "cal.yaml:3:7: mass must be a number, got 'heavy'");
  EXPECT_EQ(errorOf("force_bias: [0, 0, 0]\nmass: 1\ncom: [0, 0, 0]\n"),
            "cal.yaml:1:1: missing key 'torque_bias'");
  // Malformed YAML (an unclosed flow sequence) still names a place and never crashes.
  EXPECT_EQ(errorOf("force_bias: [0, 0\n").rfind("cal.yaml:", 0), 0u);
  EXPECT_EQ(errorOf("mass: -1\nforce_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\ncom: [0, 0, 0]\n"),
            "cal.yaml:1:7: mass must not be negative");
}

// Found by tests/fuzz/calibration_fuzz.cpp: a map where yaml-cpp expects text threw yaml-cpp's
// own exception ("bad conversion", no file name) instead of a CalibrationFileError.
TEST(CalibrationFile, ValuesThatAreNotTextAreErrors) {
  const std::string good =
      "force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: 1\ncom: [0, 0, 0]\n";
  EXPECT_EQ(errorOf("sensor:\n  name: avatar/left/ft\n" + good),
            "cal.yaml:2:3: sensor must be text");
  EXPECT_EQ(errorOf("[a, b]: 1\n" + good), "cal.yaml:1:1: a key must be text");
  EXPECT_EQ(errorOf(good + "residuals: {[x]: 0}\n"), "cal.yaml:5:13: a key must be text");
}

// A pose count of 1e300 was undefined behaviour (the cast to int); 2.5 was read as 2.
TEST(CalibrationFile, PosesMustBeAWholeCount) {
  const std::string good =
      "force_bias: [0, 0, 0]\ntorque_bias: [0, 0, 0]\nmass: 1\ncom: [0, 0, 0]\n";
  const std::string why = ": poses must be a whole number of poses, 0..1000000000";
  EXPECT_EQ(errorOf(good + "poses: 1e300\n"), "cal.yaml:5:8" + why);
  EXPECT_EQ(errorOf(good + "poses: 2.5\n"), "cal.yaml:5:8" + why);
  EXPECT_EQ(errorOf(good + "poses: -1\n"), "cal.yaml:5:8" + why);
  EXPECT_EQ(parseCalibrationFile(good + "poses: 1000000000\n", "cal.yaml").poses, 1000000000);
}

// Found by the fuzz target's round trip (on hand-written seeds): the writer put the sensor's name
// into the file as it was, so a name with ": " or "#" in it, or "null", made a file that its own
// reader refused or read differently.
TEST(CalibrationFile, AnySensorNameRoundTrips) {
  for (const std::string name : {"a: b", "#1", "null", "~", "- left", "tab\there", "line\nbreak",
                                 "quote\"back\\slash", "[x]", "{y}", "caf\xC3\xA9", " padded "}) {
    CalibrationFile f;
    f.sensor = name;
    const std::string text = calibrationFileText(f);
    EXPECT_EQ(parseCalibrationFile(text, "x.yaml").sensor, name) << text;
  }
  // Names as the bench gives them stay as they were.
  CalibrationFile f;
  f.sensor = "operator/right/ft";
  EXPECT_NE(calibrationFileText(f).find("\nsensor: operator/right/ft\n"), std::string::npos);
}

}  // namespace
}  // namespace hil::calibration

namespace hil::calibration {
namespace {

// What a station does with the file: load it into the operator controller's compensation. The
// loaded calibration must strip bias and mounted weight from a reading, leaving the push.
TEST(CalibrationFile, LoadedCalibrationCompensatesAReading) {
  CalibrationFile f;
  f.result.calibration.force_bias << 1.0, 2.0, -3.0;
  f.result.calibration.torque_bias << 0.1, 0.0, 0.2;
  f.result.calibration.mass = 0.5;
  f.result.calibration.com_S << 0.0, 0.0, 0.05;
  const controllers::FtCalibration loaded =
      parseCalibrationFile(calibrationFileText(f), "x.yaml").result.calibration;
  // Gravity along the sensor's -x; a push of 4 N along z at the sensor origin.
  const controllers::Vector3d g_S(-9.81, 0, 0);
  controllers::Vector6d reading;
  // By hand: force = bias + m g + push = (1 - 4.905, 2, -3 + 4); torque = bias + c x m g with
  // c x (m g) = (0, 0, 0.05) x (-4.905, 0, 0) = (0, -0.24525, 0).
  reading << 1.0 - 4.905, 2.0, 1.0, 0.1, -0.24525, 0.2;
  controllers::Vector6d push;
  push << 0, 0, 4, 0, 0, 0;
  EXPECT_NEAR((loaded.compensate(reading, g_S) - push).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace hil::calibration
