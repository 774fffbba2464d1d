// The scenario parser: every kind of mistake is reported at the right file:line:column (one
// table of bad files; the positions in the comments are counted by hand from the YAML beside
// them, 1-based, with the frame's three lines on top), good files read to the values written in
// them, and what a file leaves out takes the documented default.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "hil/scenario/parser.hpp"

namespace hil::scenario {
namespace {

namespace fs = std::filesystem;

const fs::path kDataDir = fs::path(HIL_SOURCE_DIR) / "tests" / "data" / "scenarios";
// Inline documents are parsed as if they were this file, so `worlds/test-world.yaml` resolves
// beside it (the file itself need not exist).
const fs::path kInlineFile = kDataDir / "inline.yaml";

std::vector<Diagnostic> errorsOf(std::string_view yaml) {
  return parseScenarioText(yaml, kInlineFile).errors;
}

std::string dump(const std::vector<Diagnostic>& errors) {
  std::string out;
  for (const auto& e : errors) out += "\n  " + e.str();
  return out;
}

/// An error at exactly line:column whose message contains `fragment`.
::testing::AssertionResult hasError(const std::vector<Diagnostic>& errors, int line, int column,
                                    std::string_view fragment) {
  for (const auto& e : errors) {
    if (e.line == line && e.column == column && e.message.find(fragment) != std::string::npos) {
      if (e.file != kInlineFile.string()) {
        return ::testing::AssertionFailure() << "wrong file name: " << e.file;
      }
      return ::testing::AssertionSuccess();
    }
  }
  return ::testing::AssertionFailure() << "no error " << line << ":" << column << " with '"
                                       << fragment << "'; got:" << dump(errors);
}

template <class T, class V>
const T& as(const V& variant) {
  const T* value = std::get_if<T>(&variant);
  if (value == nullptr) throw std::runtime_error("unexpected alternative");
  return *value;
}

// --- bad files: every mistake at its line and column -------------------------------------------

// Most documents are the three required keys (lines 1-3), the blocks under test from line 4 on,
// and one criterion: framed() writes that frame. headed() writes the keys alone, for documents
// with criteria of their own.
const std::string kHead = "scenario: t\nduration: 10\nworld: worlds/test-world.yaml\n";
const std::string kTail = "criteria:\n  - {type: within_limits, arm: all}\n";

std::string framed(std::string_view blocks) { return kHead + std::string(blocks) + kTail; }
std::string headed(std::string_view rest) { return kHead + std::string(rest); }

/// One error a document must report: at exactly line:column, its message containing `fragment`.
struct ExpectedError {
  int line;
  int column;
  std::string_view fragment;
};

struct BadFile {
  std::string_view name;  ///< the test's name
  std::string yaml;
  /// The exact number of errors where the case pins it; otherwise other errors may come too.
  std::optional<std::size_t> count;
  std::vector<ExpectedError> errors;
};

/// gtest names a failing case by this.
void PrintTo(const BadFile& bad, std::ostream* out) { *out << bad.name; }

const std::vector<BadFile>& badFiles() {
  static const std::vector<BadFile> kCases{
      // --- top level
      {"UnknownTopLevelKeyIsAnErrorWithASuggestion",
       "scenario: t\nduration: 10\nwrold: worlds/test-world.yaml\n" + kTail,
       2,
       {{3, 1, "unknown key 'wrold' (did you mean 'world'?)"},
        // The mapping starts at its first key: 1:1.
        {1, 1, "missing required key 'world'"}}},
      // "duration: " is 10 characters: the value starts in column 11.
      {"WrongTypeIsReportedAtTheValue",
       "scenario: t\nduration: ten\nworld: worlds/test-world.yaml\n" + kTail,
       std::nullopt,
       {{2, 11, "duration must be a number, got 'ten'"}}},
      // A quoted number is text, not a number (its mark is the opening quote).
      {"QuotedNumberIsText",
       "scenario: t\nduration: \"10\"\nworld: worlds/test-world.yaml\n" + kTail,
       std::nullopt,
       {{2, 11, "must be a number"}}},
      // --- expect: a negative control names criteria. "expect: {fail: [within_limits-1, " is
      // 33 characters: the misspelt id starts in column 34.
      {"ExpectNamesAnUnknownCriterion",
       framed("") + "expect: {fail: [within_limits-1, within_limit-1]}\n",
       1,
       {{6, 34,
         "expect: fail: no criterion has the id 'within_limit-1' (did you mean "
         "'within_limits-1'?)"}}},
      {"ExpectListsACriterionTwice",
       framed("") + "expect: {fail: [within_limits-1, within_limits-1]}\n",
       1,
       {{6, 34, "criterion 'within_limits-1' is listed twice"}}},
      {"ExpectFailIsAListOfIds",
       framed("") + "expect: {fail: within_limits-1, pass: []}\n",
       2,
       {{6, 16, "expect: fail must be a list of one or more criterion ids"},
        {6, 33, "unknown key 'pass'"}}},
      {"ExpectFailIsNotEmpty",
       framed("") + "expect: {fail: []}\n",
       1,
       {{6, 16, "must be a list of one or more criterion ids"}}},
      {"ExpectWithoutFail",
       framed("") + "expect: {}\n",
       1,
       {{6, 9, "missing required key 'fail'"}}},
      {"OutOfRangeDuration",
       "scenario: t\nduration: -1\nworld: worlds/test-world.yaml\n" + kTail,
       std::nullopt,
       {{2, 11, "duration must be greater than 0, got -1 s"}}},
      // "link: {latency: 0.002, loss: " is 29 characters: 1.5 starts in column 30.
      {"OutOfRangeProbability",
       framed("link: {latency: 0.002, loss: 1.5}\n"),
       std::nullopt,
       {{4, 30, "loss is a probability: it must lie in [0, 1], got 1.5"}}},
      // "link: {transport: " is 18 characters: the value starts in column 19.
      {"LinkTransportIsInProcessOrUdp",
       framed("link: {transport: tcp}\n"),
       std::nullopt,
       {{4, 19, "tcp"}}},
      {"EmptyValueIsReportedAtItsKey",
       "scenario: t\nduration:\nworld: worlds/test-world.yaml\n" + kTail,
       1,
       {{2, 1, "'duration' has no value"}}},
      {"ReportsEveryErrorOfAFile",
       headed(R"(link: {latency: -0.1, jitter: 0.001, loss: 2}
criteria:
  - {type: within_limits, arm: all, during: [5, 1]}
  - {type: tracking, arm: avatar/right, max_eror: 0.01}
)"),
       5,
       {{4, 17, "latency must not be negative"},     // "link: {latency: " = 16
        {4, 44, "loss is a probability"},            // after "..., loss: " = 43
        {6, 45, "must end after it starts"},         // '[' after "during: "
        {7, 5, "missing required key 'max_error'"},  // the '{'
        {7, 41, "unknown key 'max_eror' (did you mean 'max_error'?)"}}},
      {"DuplicateKey",
       "scenario: t\nduration: 10\nduration: 20\nworld: worlds/test-world.yaml\n" + kTail,
       1,
       {{3, 1, "duplicate key 'duration' (first at line 2)"}}},
      // "controllers: {operator: {predictive_model: " is 43 characters.
      {"BooleansAreTrueOrFalseOnly",
       framed("controllers: {operator: {predictive_model: yes}}\n"),
       std::nullopt,
       {{4, 44, "must be true or false, got 'yes'"}}},
      // A tab where indentation is looked for: line 2, column 1.
      {"TabIndentationIsMalformedYaml",
       "scenario: t\n\tduration: 10\n",
       1,
       {{2, 1, "YAML syntax error"}}},
      // An alias to an anchor that was never defined: the '*' after "duration: ".
      {"UndefinedAliasIsMalformedYaml",
       "scenario: t\nduration: *nope\n",
       1,
       {{2, 11, "YAML syntax error"}}},
      {"EmptyFile", "", std::nullopt, {{1, 1, "the file is empty"}}},
      {"ListIsNotAScenario",
       "- a\n- b\n",
       std::nullopt,
       {{1, 1, "scenario file must be a mapping"}}},
      // The second document starts at its "---" on line 2.
      {"SecondDocument",
       "scenario: t\n---\nscenario: u\n",
       std::nullopt,
       {{2, 1, "one YAML document"}}},
      // A stray ',' outside any collection: yaml-cpp's LoadAll loops forever on it (the fuzzer
      // found it); the parser reports it at the comma (line 2, column 1) and returns.
      {"StrayComma", "scenario: t\n, duration: 10\n", std::nullopt, {{2, 1, "YAML syntax error"}}},
      {"StrayCommaAlone", ",", std::nullopt, {{1, 1, "YAML syntax error"}}},

      // --- stations
      // '"' of the first URI after "  avatar: {arms: {right: " (25 characters); the second
      // after that URI (19 characters, columns 26-44) and "}, hands: " (columns 45-54).
      {"DeviceUris",
       framed(R"(stations:
  avatar: {arms: {right: "fcii://172.16.0.2"}, hands: "svh:///dev/ttyUSB0"}
)"),
       2,
       {{5, 26, "no driver for URI scheme 'fcii' (did you mean 'fci'?)"},
        {5, 55, "a device URI names one device"}}},
      // Gloves are the operator's: on the avatar the key is unknown ('{' in column 11).
      {"DeviceKindsBelongToTheirStation",
       framed(R"(stations:
  avatar: {gloves: sim}
)"),
       std::nullopt,
       {{5, 12, "unknown key 'gloves'"}}},
      // "  - {type: holds_pose, arm: " is 28 characters.
      {"ReferenceToAnAbsentArm",
       headed(R"(stations:
  avatar: {arms: {left: none}, ft: {left: none}}
criteria:
  - {type: holds_pose, arm: avatar/left, during: [1, 2], max_drift: 0.01}
)"),
       1,
       {{7, 29, "the avatar/left arm is none in stations"}}},
      // The F/T sensor has nothing to sit on without its arm: reported at the station's mapping.
      {"SensorWithoutItsArm",
       framed(R"(stations:
  avatar: {arms: {left: none}}
)"),
       std::nullopt,
       {{5, 11, "the left ft sensor needs the left arm"}}},

      // A real arm carries real devices: a simulated sensor (at its value, 58 characters in) or
      // a hand left to the default sim (at the station's mapping) cannot be mounted on it.
      {"SimulatedSensorOnARealArm",
       framed(R"(stations:
  avatar: {arms: {right: "fci://172.16.0.2"}, ft: {right: sim}, hands: {right: none}}
calibration: {}
)"),
       1,
       {{5, 59,
         "ft: right is sim, but it is mounted on a real arm (fci://172.16.0.2): must be "
         "real"}}},
      {"DefaultSimulatedHandOnARealArm",
       framed(R"(stations:
  avatar: {arms: {right: "fci://172.16.0.2"}, ft: {right: "hexe://192.168.1.1"}}
calibration: {avatar: {right: calibration/avatar-right-biased.yaml}}
)"),
       1,
       {{5, 11, "hands: right is sim, but it is mounted on a real arm"}}},

      // --- calibration
      // A real sensor without its calibration file: at the URI ("  avatar: {ft: {right: " = 23).
      {"RealSensorWithoutCalibration",
       framed(R"(stations:
  avatar: {ft: {right: "hexe://192.168.1.1"}}
)"),
       1,
       {{5, 24,
         "'hexe://192.168.1.1' is a real F/T sensor without a calibration: run `hil "
         "calibrate-ft"}}},
      // "calibration: {avatar: {left: " is 29 characters, "...{right: " 30.
      {"CalibrationOfASideWithoutSensor",
       framed(R"(stations:
  avatar: {ft: {left: none}}
calibration: {avatar: {left: calibration/avatar-right-biased.yaml}}
)"),
       1,
       {{6, 30, "the avatar left side has no F/T sensor to calibrate"}}},
      {"MissingCalibrationFile",
       framed(R"(calibration: {avatar: {right: calibration/no-such.yaml}}
)"),
       1,
       {{4, 31, "calibration: avatar: right 'calibration/no-such.yaml' not found"}}},
      // The calibration file's own position follows the scenario's: mass is on its line 4.
      {"MalformedCalibrationFile",
       framed(R"(calibration: {avatar: {right: calibration/malformed.yaml}}
)"),
       1,
       {{4, 31, "calibration/malformed.yaml:4:7: mass must be a number, got 'heavy'"}}},
      {"CalibrationKeysAreStationsAndSides",
       framed(R"(calibration: {avatar: {middle: calibration/avatar-right-biased.yaml}}
)"),
       std::nullopt,
       {{4, 24, "unknown key 'middle'"}}},

      // --- events
      {"TwoTriggers",
       framed(R"(events:
  - id: e
    at: 1.0
    when: {signal: link/up/delay, above: 0.1}
    action: user_stop
    arm: all
)"),
       std::nullopt,
       {{7, 5, "event 'e' has two triggers"}}},
      {"NoTrigger",
       framed(R"(events:
  - id: e
    action: user_stop
    arm: all
)"),
       std::nullopt,
       {{5, 5, "event 'e' has no trigger"}}},
      {"DelayWithATime",
       framed(R"(events:
  - id: e
    at: 1.0
    delay: 0.5
    action: user_stop
    arm: all
)"),
       std::nullopt,
       {{7, 5, "delay belongs to a when trigger"}}},
      // "    action: " is 12 characters.
      {"UnknownAction",
       framed(R"(events:
  - id: e
    at: 1.0
    action: jump
)"),
       std::nullopt,
       {{7, 13, "unknown value 'jump'"}}},
      {"MissingArgument",
       framed(R"(events:
  - id: p
    at: 1
    action: push
    body: avatar/right/palm
    force: [0, 0]
)"),
       2,
       {{5, 5, "event 'p': missing required key 'duration'"},
        {9, 12, "force must have 3 numbers, got 2"}}},  // "    force: " = 11
      // The second id's value: "  - {id: " is 9 characters.
      {"EventIdUsedTwice",
       framed(R"(events:
  - {id: e, at: 1, action: user_stop, arm: all}
  - {id: e, at: 2, action: user_release, arm: all}
)"),
       std::nullopt,
       {{6, 10, "event id 'e' is used twice (first at line 5)"}}},
      // "  - {id: e, at: " is 16 characters.
      {"EventTimeAfterTheEnd",
       framed(R"(events:
  - {id: e, at: 11, action: user_stop, arm: all}
)"),
       std::nullopt,
       {{5, 17, "after the end of the run (duration 10 s)"}}},
      // Each signal value follows "  - {id: a, when: {signal: " (27 characters).
      {"SignalNames",
       framed(R"(events:
  - {id: a, when: {signal: avatar/right/q, above: 1}, action: user_stop, arm: all}
  - {id: b, when: {signal: avatar/right/arm/qq, component: 0, above: 1}, action: user_stop, arm: all}
  - {id: c, when: {signal: avatar/right/glove/flexion, component: 0, above: 1}, action: user_stop, arm: all}
  - {id: d, when: {signal: link/sideways/delay, above: 1}, action: user_stop, arm: all}
)"),
       4,
       {{5, 28, "a signal is named <station>/<side>/<device>/<quantity>"},
        {6, 28, "unknown arm quantity 'qq'"},
        {7, 28, "is not recorded in this scenario"},
        {8, 28, "link/up/<quantity> or link/down/<quantity>"}}},
      // The `when` mapping's '{' is in column 19; the index after "..., component: " in 59.
      {"SignalComponents",
       framed(R"(events:
  - {id: a, when: {signal: avatar/right/arm/q, above: 1}, action: user_stop, arm: all}
  - {id: b, when: {signal: avatar/right/arm/q, component: 7, above: 1}, action: user_stop, arm: all}
)"),
       2,
       {{5, 19, "avatar/right/arm/q has 7 values; give a component"},
        {6, 59, "index 7 is out of range"}}},
      // Row 5: "  - {id: f, at: 1, action: sensor_fault, sensor: avatar/right/ft, kind: bias, value: "
      // is 85 characters; row 6 has "dropout" (3 more than "bias"), so its `value` key is in 82.
      {"SensorFaultValues",
       framed(R"(events:
  - {id: f, at: 1, action: sensor_fault, sensor: avatar/right/ft, kind: bias, value: [1, 2, 3]}
  - {id: g, at: 1, action: sensor_fault, sensor: avatar/right/ft, kind: dropout, value: 1}
)"),
       2,
       {{5, 86, "value must have 6 numbers, got 3"}, {6, 82, "a dropout fault takes no value"}}},
      // `hole` starts in column 93 of the first line, the second's value in column 93.
      {"HoleOfACylinder",
       framed("events:\n  - {id: p, at: 0, action: spawn, object: part, shape: cylinder, radius: "
              "0.01, length: 0.1, hole: [0.01, 0.01], xyz: [0, 0, 1]}\n"),
       std::nullopt,
       {{5, 93, "hole does not apply to a cylinder"}}},
      {"HoleWiderThanTheBox",
       framed("events:\n  - {id: p, at: 0, action: spawn, object: part, shape: box, size: [0.06, "
              "0.06, 0.02], hole: [0.07, 0.01], xyz: [0, 0, 1]}\n"),
       std::nullopt,
       {{5, 93, "must be smaller than the box's x and y"}}},

      // --- the modelled human
      // Keyframe mappings open in column 9 ("      - {"); the t value is in column 13.
      {"HandKeyframes",
       framed(R"(operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 2.0, xyz: [0.5, 0, 0.1]}
      - {t: 1.0, offset: [0.1, 0, 0]}
      - {t: 3.0, pose: start, offset: [0, 0, 0]}
)"),
       3,
       {{8, 9, "missing required key 'rpy'"},
        {9, 13, "must be later than the keyframe before (t = 2 s)"},
        {10, 9, "give exactly one target"}}},
      // "      - {t: 1, flexion: [0.2, 0.2, " is 35 characters: 1.2 is in column 36.
      {"FingerFlexionInUnitRange",
       framed(R"(operator:
  left:
    fingers:
      - {t: 1, flexion: [0.2, 0.2, 1.2, 0.2, 0.2]}
)"),
       std::nullopt,
       {{7, 36, "flexion[2] must lie in [0, 1], got 1.2"}}},

      // --- fixtures
      {"MissingWorld",
       "scenario: t\nduration: 10\nworld: worlds/missing.yaml\n" + kTail,
       std::nullopt,
       {{3, 8, "world file 'worlds/missing.yaml' not found"}}},
      // "  left: {motion: " is 17 characters.
      {"MissingMotion",
       framed(R"(operator:
  left: {motion: motions/missing.csv}
)"),
       std::nullopt,
       {{5, 18, "motion file 'motions/missing.csv' not found"}}},

      // --- criteria
      // "  - {type: holds_pose, arm: avatar/right, during: " is 50 characters; "  - {type: reflex,
      // arm: avatar/right, after: " is 45.
      {"CriteriaNamingUnknownEvents",
       headed(R"(events:
  - {id: push, at: 1, action: push, body: avatar/right/palm, force: [0, 0, -10], duration: 0.1}
criteria:
  - {type: holds_pose, arm: avatar/right, during: pusj, max_drift: 0.01}
  - {type: reflex, arm: avatar/right, after: nope, within: 0.1}
)"),
       2,
       {{7, 51, "no event has the id 'pusj' (did you mean 'push'?)"},
        {8, 46, "no event has the id 'nope'"}}},
      {"UnknownCriterionType",
       headed("criteria:\n  - {type: reflx, arm: all}\n"),
       std::nullopt,
       {{5, 12, "unknown value 'reflx' (did you mean 'reflex'?)"}}},
      // The default id of the first is within_limits-1; the second takes it explicitly.
      {"CriterionIdUsedTwice",
       headed(R"(criteria:
  - {type: within_limits, arm: all}
  - {id: within_limits-1, type: no_reflex, arm: all}
)"),
       std::nullopt,
       {{6, 10, "criterion id 'within_limits-1' is used twice (first at line 5)"}}},
      {"EmptyCriteria", headed("criteria: []\n"), std::nullopt, {{4, 11, "criteria is empty"}}},
      // "  - {type: brake, side: " is 24 characters.
      {"BrakeNeedsTheGlove",
       headed(R"(stations: {operator: {gloves: {left: none}}}
events: [{id: e, at: 1, action: mark}]
criteria:
  - {type: brake, side: left, finger: all, engaged: true, after: e, within: 0.1}
)"),
       std::nullopt,
       {{7, 25, "the operator's left glove is none in stations"}}},
  };
  return kCases;
}

class BadScenario : public ::testing::TestWithParam<BadFile> {};

TEST_P(BadScenario, ReportsItsErrors) {
  const BadFile& bad = GetParam();
  const auto errors = errorsOf(bad.yaml);
  if (bad.count) {
    ASSERT_EQ(errors.size(), *bad.count) << dump(errors);
  }
  for (const ExpectedError& expected : bad.errors) {
    EXPECT_TRUE(hasError(errors, expected.line, expected.column, expected.fragment));
  }
  // Sorted by position.
  EXPECT_TRUE(std::is_sorted(errors.begin(), errors.end(), [](const auto& a, const auto& b) {
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  }));
}

INSTANTIATE_TEST_SUITE_P(ScenarioParser, BadScenario, ::testing::ValuesIn(badFiles()),
                         [](const ::testing::TestParamInfo<BadFile>& bad) {
                           return std::string(bad.param.name);
                         });

TEST(ScenarioParser, MissingFileHasNoPosition) {
  const auto missing = parseScenarioFile(kDataDir / "no-such-file.yaml");
  ASSERT_EQ(missing.errors.size(), 1U);
  EXPECT_EQ(missing.errors[0].line, 0);
  EXPECT_EQ(missing.errors[0].str(), (kDataDir / "no-such-file.yaml").string() +
                                         ": cannot open the file (missing or not readable)");
}

// --- fixture lookup ----------------------------------------------------------------------------

class FixtureRoot : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        fs::temp_directory_path() /
        ("hil-scenario-root-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_ / "repo" / "fixtures" / "worlds");
    fs::create_directories(root_ / "repo" / "scenarios" / "ci");
    std::ofstream(root_ / "repo" / "fixtures" / "worlds" / "w.yaml") << "gravity: [0, 0, -9.81]\n";
    std::ofstream(root_ / "repo" / "scenarios" / "ci" / "beside.yaml") << "gravity: [0, 0, 0]\n";
  }
  void TearDown() override { fs::remove_all(root_); }

  ParseResult parseWithWorld(const fs::path& scenario, const std::string& world) {
    std::ofstream(scenario) << "scenario: t\nduration: 1\nworld: " << world
                            << "\ncriteria:\n  - {type: within_limits, arm: all}\n";
    return parseScenarioFile(scenario);
  }

  fs::path root_;
};

TEST_F(FixtureRoot, RepositoryRootIsTheNearestParentHoldingFixtures) {
  const fs::path scenario = root_ / "repo" / "scenarios" / "ci" / "s.yaml";
  const auto root = findRepositoryRoot(scenario.parent_path());
  ASSERT_TRUE(root.has_value());
  EXPECT_EQ(*root, (root_ / "repo").lexically_normal());
  const auto result = parseWithWorld(scenario, "fixtures/worlds/w.yaml");
  ASSERT_TRUE(result.ok()) << dump(result.errors);
  EXPECT_EQ(result.scenario->world,
            (root_ / "repo" / "fixtures" / "worlds" / "w.yaml").lexically_normal());
}

TEST_F(FixtureRoot, BesideTheScenarioComesFirst) {
  const fs::path scenario = root_ / "repo" / "scenarios" / "ci" / "s.yaml";
  const auto result = parseWithWorld(scenario, "beside.yaml");
  ASSERT_TRUE(result.ok()) << dump(result.errors);
  EXPECT_EQ(result.scenario->world,
            (root_ / "repo" / "scenarios" / "ci" / "beside.yaml").lexically_normal());
}

TEST_F(FixtureRoot, WithoutARootTheErrorSaysSo) {
  fs::create_directories(root_ / "loose");
  const fs::path scenario = root_ / "loose" / "s.yaml";
  if (findRepositoryRoot(scenario.parent_path()))
    GTEST_SKIP() << "a parent of the temp folder holds fixtures/";
  const auto result = parseWithWorld(scenario, "fixtures/worlds/w.yaml");
  ASSERT_EQ(result.errors.size(), 1U) << dump(result.errors);
  EXPECT_EQ(result.errors[0].line, 3);
  EXPECT_EQ(result.errors[0].column, 8);
  EXPECT_NE(result.errors[0].message.find("no repository root"), std::string::npos);
}

// --- good files --------------------------------------------------------------------------------

TEST(ScenarioParser, MinimalFileTakesTheDefaults) {
  const auto result = parseScenarioFile(kDataDir / "good" / "minimal.yaml");
  ASSERT_TRUE(result.ok()) << dump(result.errors);
  const Scenario& s = *result.scenario;
  EXPECT_EQ(s.name, "minimal");
  EXPECT_EQ(s.description, "");
  EXPECT_EQ(s.duration, 10.0);
  EXPECT_EQ(s.seed, 0U);
  EXPECT_EQ(s.world, (kDataDir / "worlds" / "test-world.yaml").lexically_normal());
  for (const Side side : kSides) {
    const auto i = static_cast<std::size_t>(side);
    EXPECT_TRUE(s.stations.operator_station.arms[i].simulated());
    EXPECT_TRUE(s.stations.operator_station.ft[i].simulated());
    EXPECT_TRUE(s.stations.operator_station.gloves[i].simulated());
    EXPECT_FALSE(s.stations.operator_station.hands[i].present());
    EXPECT_TRUE(s.stations.avatar.arms[i].simulated());
    EXPECT_TRUE(s.stations.avatar.ft[i].simulated());
    EXPECT_TRUE(s.stations.avatar.hands[i].simulated());
    EXPECT_FALSE(s.stations.avatar.gloves[i].present());
    const OperatorSide& op = s.operator_script.sides[i];
    EXPECT_FALSE(op.scripted);
    EXPECT_TRUE(op.hand.empty());
    EXPECT_EQ(op.stiffness, 400.0);
    EXPECT_EQ(op.damping, 40.0);
    EXPECT_EQ(op.rotational_stiffness, 10.0);
    EXPECT_EQ(op.rotational_damping, 1.0);
  }
  for (const LinkParams* p : {&s.link.up, &s.link.down}) {
    EXPECT_EQ(p->latency, 0.0);
    EXPECT_EQ(p->jitter, 0.0);
    EXPECT_EQ(p->loss, 0.0);
    EXPECT_EQ(p->reorder, 0.0);
  }
  EXPECT_FALSE(s.controllers.operator_arm.predictive_model.has_value());
  EXPECT_FALSE(s.controllers.avatar_arm.init_duration.has_value());
  EXPECT_TRUE(s.events.empty());
  ASSERT_EQ(s.criteria.size(), 1U);
  EXPECT_EQ(s.criteria[0].id, "within_limits-1");
  const auto& limits = as<WithinLimitsCriterion>(s.criteria[0].spec);
  EXPECT_TRUE(limits.arm.all);
  EXPECT_EQ(limits.during.kind, Window::Kind::kWholeRun);
  EXPECT_EQ(s.criteria[0].where.line, 6);
  EXPECT_EQ(s.criteria[0].where.column, 5);
}

TEST(ScenarioParser, FullFileReadsEveryValue) {
  const auto result = parseScenarioFile(kDataDir / "good" / "full.yaml");
  ASSERT_TRUE(result.ok()) << dump(result.errors);
  const Scenario& s = *result.scenario;
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.description, "Every key of the format.");
  EXPECT_EQ(s.duration, 30.0);
  EXPECT_EQ(s.seed, 42U);

  constexpr auto L = static_cast<std::size_t>(Side::kLeft);
  constexpr auto R = static_cast<std::size_t>(Side::kRight);
  const auto& op = s.stations.operator_station;
  const auto& av = s.stations.avatar;
  EXPECT_EQ(op.gloves[R].kind, DeviceBinding::Kind::kReal);
  EXPECT_EQ(op.gloves[R].uri, "senseglove://right");
  EXPECT_FALSE(op.gloves[L].present());
  EXPECT_EQ(av.arms[R].uri, "fci://172.16.0.2");
  EXPECT_EQ(av.arms[R].scheme(), "fci");
  EXPECT_TRUE(av.arms[L].simulated());
  EXPECT_EQ(av.ft[R].uri, "hexe://192.168.1.1");
  EXPECT_TRUE(av.ft[L].simulated());  // a side left out of {left, right} is simulated
  EXPECT_EQ(av.hands[R].scheme(), "svh");
  EXPECT_EQ(av.hands[L].uri, "smp+can://can0?module=12");
  EXPECT_EQ(av.ft[R].where.line, 12);  // where the file binds it
  EXPECT_EQ(av.ft[R].where.column, 17);
  // The calibration file, read: its values as written (tests/data/scenarios/calibration).
  ASSERT_TRUE(av.ft_calibration[R].has_value());
  EXPECT_FALSE(av.ft_calibration[L].has_value());
  EXPECT_FALSE(op.ft_calibration[R].has_value());
  const FtCalibrationFile& cal = *av.ft_calibration[R];
  EXPECT_EQ(cal.file, (kDataDir / "calibration" / "avatar-right-biased.yaml").lexically_normal());
  EXPECT_EQ(cal.force_bias, (Vec3{1.5, -2.0, 3.0}));
  EXPECT_EQ(cal.torque_bias, (Vec3{0.1, -0.05, 0.2}));
  EXPECT_EQ(cal.mass, 1.3);
  EXPECT_EQ(cal.com, (Vec3{-0.001153846154, 0, 0.100769230769}));
  EXPECT_EQ(cal.where.line, 14);

  EXPECT_EQ(s.link.up.latency, 0.002);
  EXPECT_EQ(s.link.down.latency, 0.004);  // the down override
  EXPECT_EQ(s.link.down.jitter, 0.0005);  // the rest from the common values
  EXPECT_EQ(s.link.up.loss, 0.01);
  EXPECT_EQ(s.link.down.reorder, 0.001);

  EXPECT_EQ(s.controllers.operator_arm.predictive_model, false);
  EXPECT_EQ(s.controllers.operator_arm.limit_avoidance, true);
  EXPECT_EQ(s.controllers.operator_arm.feedback_gain, 0.5);
  EXPECT_EQ(s.controllers.operator_arm.hand_feedback, false);
  ASSERT_TRUE(s.controllers.avatar_arm.stiffness.has_value());
  EXPECT_EQ((*s.controllers.avatar_arm.stiffness)[3], 40.0);
  EXPECT_EQ((*s.controllers.avatar_arm.damping)[0], 56.6);
  EXPECT_EQ(s.controllers.avatar_arm.init_duration, 2.0);
  EXPECT_EQ(s.controllers.avatar_arm.recovery_retry, 2.0);

  const OperatorSide& right = s.operator_script.sides[R];
  ASSERT_EQ(right.hand.size(), 3U);
  EXPECT_EQ(right.hand[0].kind, HandKeyframe::Kind::kStart);
  EXPECT_EQ(right.hand[1].kind, HandKeyframe::Kind::kAbsolute);
  EXPECT_EQ(right.hand[1].t, 3.0);
  EXPECT_EQ(right.hand[1].xyz, (Vec3{0.50, -0.20, 0.15}));
  EXPECT_EQ(right.hand[1].rpy, (Vec3{0.0, 1.57, 0.0}));
  EXPECT_EQ(right.hand[2].kind, HandKeyframe::Kind::kOffset);
  EXPECT_EQ(right.hand[2].xyz, (Vec3{0.10, 0.0, -0.05}));
  ASSERT_EQ(right.fingers.size(), 2U);
  EXPECT_EQ(right.fingers[0].flexion, (Vec5{0, 0, 0, 0, 0}));
  EXPECT_EQ(right.fingers[1].flexion, (Vec5{0.6, 0.8, 0.8, 0.8, 0.8}));
  EXPECT_EQ(right.stiffness, 300.0);
  EXPECT_EQ(right.damping, 30.0);
  EXPECT_EQ(right.rotational_stiffness, 10.0);
  const OperatorSide& left = s.operator_script.sides[L];
  EXPECT_TRUE(left.scripted);
  EXPECT_EQ(left.motion, (kDataDir / "motions" / "left-reach.csv").lexically_normal());

  ASSERT_EQ(s.events.size(), 12U);
  const auto& push = as<PushAction>(s.events[0].action);
  EXPECT_EQ(s.events[0].id, "push");
  EXPECT_EQ(s.events[0].at, 5.0);
  EXPECT_EQ(push.body, "avatar/right/palm");
  EXPECT_EQ(push.force, (Vec3{0, 0, -60}));
  EXPECT_EQ(push.torque, (Vec3{0, 0, 0}));
  EXPECT_EQ(push.duration, 0.2);
  const Event& cut = s.events[1];
  ASSERT_TRUE(cut.when.has_value());
  EXPECT_FALSE(cut.at.has_value());
  EXPECT_EQ(cut.when->signal, "avatar/right/hand/current");
  EXPECT_EQ(cut.when->component.kind, SignalCondition::Component::Kind::kMax);
  EXPECT_EQ(cut.when->comparison, SignalCondition::Comparison::kAbove);
  EXPECT_EQ(cut.when->threshold, 0.25);
  EXPECT_EQ(cut.delay, 0.1);
  EXPECT_EQ(as<LinkOutageAction>(cut.action).direction, LinkDirection::kUp);
  EXPECT_EQ(as<LinkOutageAction>(cut.action).duration, 1.5);
  const auto& spawn = as<SpawnAction>(s.events[2].action);
  ASSERT_TRUE(spawn.shape.has_value());
  EXPECT_EQ(spawn.shape->kind, ObjectShape::Kind::kBox);
  EXPECT_EQ(spawn.shape->size, (Vec3{0.1, 0.1, 0.1}));
  EXPECT_EQ(spawn.mass, 0.5);
  EXPECT_EQ(spawn.xyz, (Vec3{0.5, 0, 0.8}));
  const auto& move = as<MoveAction>(s.events[3].action);
  EXPECT_EQ(move.object, "box1");
  EXPECT_FALSE(move.rpy.has_value());
  EXPECT_EQ(move.duration, 2.0);
  const auto& slow = as<LinkChangeAction>(s.events[4].action);
  EXPECT_EQ(slow.latency, 0.2);
  EXPECT_FALSE(slow.loss.has_value());
  EXPECT_EQ(slow.direction, LinkDirection::kBoth);
  const auto& bias = as<SensorFaultAction>(s.events[5].action);
  EXPECT_EQ(bias.kind, SensorFaultAction::Kind::kBias);
  EXPECT_EQ(bias.sensor.kind, DeviceKind::kFt);
  EXPECT_EQ(bias.value, (std::vector<double>{1, 2, 3, 0, 0, 0}));
  const auto& noisy = as<SensorFaultAction>(s.events[6].action);
  EXPECT_EQ(noisy.sensor.kind, DeviceKind::kArm);
  EXPECT_EQ(noisy.sensor.side, Side::kLeft);
  EXPECT_EQ(noisy.value, std::vector<double>(7, 0.5));  // a scalar fills every joint
  EXPECT_FALSE(noisy.duration.has_value());
  const auto& unplug = as<DeviceFaultAction>(s.events[7].action);
  EXPECT_EQ(unplug.device.kind, DeviceKind::kHand);
  EXPECT_EQ(unplug.kind, DeviceFaultAction::Kind::kDisconnect);
  EXPECT_TRUE(as<UserStopAction>(s.events[8].action).arm.all);
  EXPECT_EQ(as<UserReleaseAction>(s.events[9].action).arm.side, Side::kRight);
  const auto& thresholds = as<CollisionThresholdsAction>(s.events[10].action);
  EXPECT_EQ(thresholds.arm.side, Side::kLeft);
  EXPECT_EQ((*thresholds.torque)[6], 12.0);
  EXPECT_EQ((*thresholds.force_contact)[5], 12.0);
  EXPECT_FALSE(thresholds.torque_contact.has_value());
  const auto& stall = as<ControllerStallAction>(s.events[11].action);
  EXPECT_EQ(stall.loop.station, Station::kAvatar);
  EXPECT_EQ(stall.duration, 0.05);

  ASSERT_EQ(s.criteria.size(), 11U);
  EXPECT_EQ(s.criteria[0].id, "stops");
  EXPECT_EQ(s.criteria[0].description, "the push stops the arm");
  EXPECT_EQ(as<ReflexCriterion>(s.criteria[0].spec).within, 0.02);
  EXPECT_EQ(s.criteria[1].id, "no_reflex-2");
  const auto& no_reflex = as<NoReflexCriterion>(s.criteria[1].spec);
  EXPECT_EQ(no_reflex.during.kind, Window::Kind::kTimes);
  EXPECT_EQ(no_reflex.during.t1, 4.5);
  EXPECT_EQ(as<RecoveredCriterion>(s.criteria[2].spec).after, "push");
  EXPECT_EQ(as<TrackingCriterion>(s.criteria[3].spec).max_angle, 0.05);
  const auto& holds = as<HoldsPoseCriterion>(s.criteria[4].spec);
  EXPECT_EQ(holds.during.kind, Window::Kind::kEvent);
  EXPECT_EQ(holds.during.event, "cut");
  EXPECT_EQ(as<FeedbackCriterion>(s.criteria[5].spec).min_force, 5.0);
  const auto& brake = as<BrakeCriterion>(s.criteria[6].spec);
  EXPECT_EQ(brake.finger, 1U);  // index
  EXPECT_TRUE(brake.engaged);
  EXPECT_TRUE(as<WithinLimitsCriterion>(s.criteria[7].spec).arm.all);
  EXPECT_EQ(as<GraspCriterion>(s.criteria[8].spec).hand, Side::kRight);
  EXPECT_EQ(as<ObjectPoseCriterion>(s.criteria[9].spec).at, 29.0);
  const auto& signal = as<SignalCriterion>(s.criteria[10].spec);
  EXPECT_EQ(signal.signal, "link/down/delay");
  EXPECT_EQ(signal.component.index, 0U);
  EXPECT_FALSE(signal.min.has_value());
  EXPECT_EQ(signal.max, 0.25);
  EXPECT_EQ(s.criteria[10].id, "signal-11");
}

TEST(ScenarioParser, ExpectFailNamesTheControlsCriteria) {
  const ParseResult r = parseScenarioText(
      headed("criteria:\n  - {id: safe, type: within_limits, arm: all}\n"
             "  - {type: no_reflex, arm: all}\n  - {type: no_reflex, arm: avatar/right}\n"
             "expect: {fail: [no_reflex-3, safe]}\n"),
      kInlineFile);
  ASSERT_TRUE(r.ok()) << dump(r.errors);
  EXPECT_TRUE(r.scenario->has_expect);
  EXPECT_EQ(r.scenario->expect_fail, (std::vector<std::string>{"no_reflex-3", "safe"}));
  const ParseResult plain = parseScenarioText(framed(""), kInlineFile);
  ASSERT_TRUE(plain.ok()) << dump(plain.errors);
  EXPECT_FALSE(plain.scenario->has_expect);
}

TEST(ScenarioParser, LinkTransport) {
  const auto in_process = parseScenarioText(framed("link: {latency: 0.002}\n"), kInlineFile);
  ASSERT_TRUE(in_process.ok()) << dump(in_process.errors);
  EXPECT_EQ(in_process.scenario->link.transport, LinkTransport::kInProcess);  // the default
  const auto udp =
      parseScenarioText(framed("link: {transport: udp, latency: 0.002}\n"), kInlineFile);
  ASSERT_TRUE(udp.ok()) << dump(udp.errors);
  EXPECT_EQ(udp.scenario->link.transport, LinkTransport::kUdp);
  EXPECT_EQ(udp.scenario->link.up.latency, 0.002);
  EXPECT_EQ(udp.scenario->link.transport_where.line, 4);
  EXPECT_EQ(udp.scenario->link.transport_where.column, 19);
  const auto up = parseScenarioText(framed("link: {up: {transport: udp}}\n"), kInlineFile);
  EXPECT_FALSE(up.ok());  // one transport for both directions
}

TEST(ScenarioParser, MarkEventsAnchorCriteria) {
  const auto result = parseScenarioText(R"(scenario: t
duration: 10
world: worlds/test-world.yaml
events:
  - {id: contact, when: {signal: avatar/right/ft/wrench, component: norm, above: 3}, delay: 0.05, action: mark}
  - {id: window, at: 2, action: mark, duration: 1.5}
criteria:
  - {type: feedback, side: right, min_force: 2, after: contact, within: 0.1}
  - {type: signal, signal: avatar/right/ft/wrench, component: 2, min: -50, max: 50, during: window}
)",
                                        kInlineFile);
  ASSERT_TRUE(result.ok()) << dump(result.errors);
  const Scenario& s = *result.scenario;
  ASSERT_EQ(s.events.size(), 2U);
  EXPECT_EQ(s.events[0].delay, 0.05);
  EXPECT_EQ(s.events[0].when->component.kind, SignalCondition::Component::Kind::kNorm);
  EXPECT_FALSE(actionDuration(s.events[0].action).has_value());
  EXPECT_EQ(actionDuration(s.events[1].action), 1.5);
  EXPECT_STREQ(actionName(s.events[1].action), "mark");
  const auto& signal = as<SignalCriterion>(s.criteria[1].spec);
  EXPECT_EQ(signal.component.index, 2U);
  EXPECT_EQ(signal.min, -50.0);
  EXPECT_EQ(signal.during.event, "window");
}

TEST(ScenarioParser, SpawnedBoxesMayHaveAHole) {
  const ParseResult ok =
      parseScenarioText(kHead +
                            "events:\n  - {id: p, at: 0, action: spawn, object: part, shape: box, "
                            "size: [0.06, 0.06, 0.02], hole: [0.02, 0.03], xyz: [0, 0, 1]}\n" +
                            kTail,
                        kInlineFile);
  ASSERT_TRUE(ok.ok()) << dump(ok.errors);
  const auto& spawn = std::get<SpawnAction>(ok.scenario->events[0].action);
  EXPECT_EQ(spawn.shape->hole, (std::array<double, 2>{0.02, 0.03}));
}

TEST(ScenarioParser, TooDeepNesting) {
  const std::string deep = std::string(600, '[') + std::string(600, ']');
  const auto errors = errorsOf(deep);
  ASSERT_EQ(errors.size(), 1U) << dump(errors);
  EXPECT_NE(errors[0].message.find("YAML nesting is too deep"), std::string::npos);
}

TEST(ScenarioParser, NeverCrashesOnOddShapes) {
  // Every block given the wrong shape: errors, no crash, no exception.
  const char* inputs[] = {
      "scenario:\nduration:\nworld:\ncriteria:\n",
      "scenario: [a]\nduration: {a: 1}\nworld: [x]\nstations: 3\nlink: []\noperator: x\n"
      "events: {a: 1}\ncriteria: x\n",
      "scenario: t\nduration: 1\nworld: worlds/test-world.yaml\nevents: [1, [2], {id: }]\n"
      "criteria: [1, {type: }, {type: signal}, {type: brake, finger: 9}]\n",
      "? [a, b]\n: c\n",
      "scenario: t\nduration: 1e400\nseed: -1\nworld: worlds/test-world.yaml\n"
      "criteria: [{type: signal, signal: link/up/delay, component: -1, min: .nan}]\n",
      "&a [*a]\n",
  };
  for (const char* input : inputs) {
    const auto result = parseScenarioText(input, kInlineFile);
    EXPECT_FALSE(result.ok()) << input;
    EXPECT_FALSE(result.errors.empty()) << input;
  }
}

// --- lead ---------------------------------------------------------------------------------------

/// A lead criterion in block form, one key a line (line 5 on), with `extra` lines after
/// min_lead; `during` is the last line.
std::string leadDoc(std::string_view extra, std::string_view during = "[1.0, 2.0]",
                    std::string_view reference = "operator/right/ctrl/q_avatar") {
  return kHead + "criteria:\n  - type: lead\n    signal: operator/right/ctrl/q_avatar_pred\n" +
         "    reference: " + std::string(reference) + "\n    component: 0\n" +
         "    min_lead: 0.1\n    max_error: 0.02\n" + std::string(extra) +
         "    during: " + std::string(during) + "\n";
}

TEST(ScenarioParser, LeadCriterion) {
  const ParseResult r =
      parseScenarioText(leadDoc("    search: 0.4\n    max_lead: 0.3\n"), kInlineFile);
  ASSERT_TRUE(r.ok()) << dump(r.errors);
  const auto& lead = as<LeadCriterion>(r.scenario->criteria[0].spec);
  EXPECT_EQ(lead.signal, "operator/right/ctrl/q_avatar_pred");
  EXPECT_EQ(lead.reference, "operator/right/ctrl/q_avatar");
  EXPECT_EQ(lead.component.index, 0U);
  EXPECT_EQ(lead.min_lead, 0.1);
  EXPECT_EQ(lead.max_lead, 0.3);
  EXPECT_EQ(lead.max_error, 0.02);
  EXPECT_EQ(lead.search, 0.4);
  EXPECT_EQ(lead.during.t0, 1.0);
  EXPECT_EQ(r.scenario->criteria[0].id, "lead-1");
  // search defaults to 0.5 s.
  const ParseResult d = parseScenarioText(leadDoc(""), kInlineFile);
  ASSERT_TRUE(d.ok()) << dump(d.errors);
  EXPECT_EQ(as<LeadCriterion>(d.scenario->criteria[0].spec).search, 0.5);
}

TEST(ScenarioParser, LeadCriterionMistakes) {
  // "    during: " is 12 characters: the window starts in column 13, on line 11, or 12 after
  // one extra line. 0.2 - 0.4 < 0: the reference before the window is not in the run.
  EXPECT_TRUE(
      hasError(parseScenarioText(leadDoc("    search: 0.4\n", "[0.2, 2.0]"), kInlineFile).errors,
               12, 13, "less than search (0.4 s) after the start"));
  // 9.8 + 0.5 > 10 (the duration).
  EXPECT_TRUE(hasError(parseScenarioText(leadDoc("", "[1.0, 9.8]"), kInlineFile).errors, 11, 13,
                       "less than search (0.5 s) before the end of the run"));
  // A window that ends before it starts.
  EXPECT_TRUE(hasError(parseScenarioText(leadDoc("", "[2.0, 1.0]"), kInlineFile).errors, 11, 13,
                       "must end after it starts"));
  // max_lead below min_lead; "    max_lead: " is 14 characters.
  EXPECT_TRUE(hasError(parseScenarioText(leadDoc("    max_lead: 0.05\n"), kInlineFile).errors, 11,
                       15, "is below min_lead = 0.1 s"));
  // A lead the search cannot reach: at the criterion (line 5, after "  - ").
  EXPECT_TRUE(hasError(parseScenarioText(leadDoc("    max_lead: 0.7\n"), kInlineFile).errors, 5, 5,
                       "does not reach the lead asked for (0.7 s)"));
  // Signals of different sizes; "    reference: " is 15 characters.
  EXPECT_TRUE(
      hasError(parseScenarioText(leadDoc("", "[1.0, 2.0]", "link/down/delay"), kInlineFile).errors,
               7, 16, "link/down/delay has 1 values and operator/right/ctrl/q_avatar_pred 7"));
  // Required keys.
  const std::string missing = kHead +
                              "criteria:\n  - {type: lead, signal: link/up/delay, reference: "
                              "link/down/delay, min_lead: 0, during: [1, 2]}\n";
  EXPECT_TRUE(hasError(parseScenarioText(missing, kInlineFile).errors, 5, 5,
                       "missing required key 'max_error'"));
}

}  // namespace
}  // namespace hil::scenario
