#include "hil/calibration/calibration_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <set>
#include <sstream>

namespace hil::calibration {

namespace {

std::string where(const std::string& source, const YAML::Mark& mark) {
  // yaml-cpp marks are 0-based; people count from 1.
  return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1) +
         ": ";
}

[[noreturn]] void fail(const std::string& source, const YAML::Node& node, const std::string& what) {
  throw CalibrationFileError(where(source, node.Mark()) + what);
}

double number(const std::string& source, const YAML::Node& node, const char* key) {
  if (!node.IsScalar()) fail(source, node, std::string(key) + " must be a number");
  try {
    const double value = node.as<double>();
    if (!std::isfinite(value)) fail(source, node, std::string(key) + " must be a finite number");
    return value;
  } catch (const YAML::Exception&) {
    fail(source, node, std::string(key) + " must be a number, got '" + node.Scalar() + "'");
  }
}

// yaml-cpp's as<std::string>() throws its own exception (not a CalibrationFileError, without
// the file's name) for a list, a map or nothing.
std::string scalarText(const std::string& source, const YAML::Node& node, const std::string& what) {
  if (!node.IsScalar()) fail(source, node, what + " must be text");
  return node.Scalar();
}

controllers::Vector3d vector3(const std::string& source, const YAML::Node& node, const char* key) {
  if (!node.IsSequence() || node.size() != 3) {
    fail(source, node, std::string(key) + " must be a list of 3 numbers");
  }
  return {number(source, node[0], key), number(source, node[1], key), number(source, node[2], key)};
}

/// `s` as a YAML scalar that reads back as exactly `s`: plain where it is a name like
/// "operator/right/ft", double-quoted otherwise. Written plain, "a: b" would be a map, "#1" a
/// comment, "null" no text at all, and the file one that its own reader refuses.
std::string yamlScalar(const std::string& s) {
  const auto name_char = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '/' ||
           c == '_' || c == '.' || c == '+' || c == '-';
  };
  bool plain = !s.empty() && s.front() != '-' && s.front() != '.';
  for (const char c : s) plain = plain && name_char(c);
  if (plain && s != "null" && s != "Null" && s != "NULL") return s;
  std::string out = "\"";
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20 || u == 0x7F) {
      constexpr char kHex[] = "0123456789ABCDEF";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xF];
    } else {
      out += c;  // UTF-8 (or any other byte >= 0x80) as it came
    }
  }
  return out + '"';
}

void writeVector(std::ostream& out, const controllers::Vector3d& v) {
  out << '[' << v.x() << ", " << v.y() << ", " << v.z() << ']';
}

}  // namespace

std::string calibrationFileText(const CalibrationFile& file) {
  const controllers::FtCalibration& c = file.result.calibration;
  std::ostringstream out;
  out << std::setprecision(9);
  out << "# F/T calibration written by hil calibrate-ft: bias and the load mounted after the\n"
         "# sensor, in the sensor frame (controllers/ft_calibration.hpp has the model).\n";
  out << "sensor: " << yamlScalar(file.sensor.empty() ? "unnamed" : file.sensor) << '\n';
  out << "measured_on: " << (file.simulated ? "simulation" : "device") << '\n';
  out << "force_bias: ";
  writeVector(out, c.force_bias);
  out << "        # N\ntorque_bias: ";
  writeVector(out, c.torque_bias);
  out << "       # Nm\nmass: " << c.mass << "                # kg\ncom: ";
  writeVector(out, c.com_S);
  out << "               # m\nposes: " << file.poses << '\n';
  out << "residuals: {rms_force: " << file.result.rms_force_residual
      << ", rms_torque: " << file.result.rms_torque_residual
      << ", max_force: " << file.result.max_force_residual
      << ", max_torque: " << file.result.max_torque_residual << "}  # N, Nm\n";
  return out.str();
}

void writeCalibrationFile(const std::string& path, const CalibrationFile& file) {
  std::ofstream out(path);
  if (!out) throw CalibrationFileError(path + ": cannot write the calibration file");
  out << calibrationFileText(file);
  if (!out) throw CalibrationFileError(path + ": write failed");
}

CalibrationFile parseCalibrationFile(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw CalibrationFileError(where(source, e.mark) + e.msg);
  }
  if (!root.IsMap()) {
    throw CalibrationFileError(source + ":1:1: a calibration file is a mapping of keys");
  }
  CalibrationFile file;
  controllers::FtCalibration& c = file.result.calibration;
  std::set<std::string> seen;
  for (const auto& entry : root) {
    const std::string key = scalarText(source, entry.first, "a key");
    const YAML::Node& value = entry.second;
    seen.insert(key);
    if (key == "sensor") {
      file.sensor = scalarText(source, value, "sensor");
    } else if (key == "measured_on") {
      const std::string on = value.IsScalar() ? value.Scalar() : "";
      if (on != "simulation" && on != "device") {
        fail(source, value, "measured_on must be 'simulation' or 'device'");
      }
      file.simulated = on == "simulation";
    } else if (key == "force_bias") {
      c.force_bias = vector3(source, value, "force_bias");
    } else if (key == "torque_bias") {
      c.torque_bias = vector3(source, value, "torque_bias");
    } else if (key == "mass") {
      c.mass = number(source, value, "mass");
      if (c.mass < 0.0) fail(source, value, "mass must not be negative");
    } else if (key == "com") {
      c.com_S = vector3(source, value, "com");
    } else if (key == "poses") {
      // A count: a fraction or a number beyond int (undefined behaviour when cast) is no count.
      const double poses = number(source, value, "poses");
      if (poses < 0 || poses > 1e9 || poses != std::floor(poses)) {
        fail(source, value, "poses must be a whole number of poses, 0..1000000000");
      }
      file.poses = static_cast<int>(poses);
    } else if (key == "residuals") {
      if (!value.IsMap()) fail(source, value, "residuals must be a mapping");
      for (const auto& r : value) {
        const std::string k = scalarText(source, r.first, "a key");
        if (k == "rms_force")
          file.result.rms_force_residual = number(source, r.second, "rms_force");
        else if (k == "rms_torque")
          file.result.rms_torque_residual = number(source, r.second, "rms_torque");
        else if (k == "max_force")
          file.result.max_force_residual = number(source, r.second, "max_force");
        else if (k == "max_torque")
          file.result.max_torque_residual = number(source, r.second, "max_torque");
        else
          fail(source, r.first, "unknown key '" + k + "' in residuals");
      }
    } else {
      fail(source, entry.first,
           "unknown key '" + key +
               "' (expected sensor, measured_on, force_bias, "
               "torque_bias, mass, com, poses, residuals)");
    }
  }
  for (const char* required : {"force_bias", "torque_bias", "mass", "com"}) {
    if (!seen.count(required)) {
      throw CalibrationFileError(source + ":1:1: missing key '" + required + "'");
    }
  }
  return file;
}

CalibrationFile readCalibrationFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CalibrationFileError(path + ": cannot open the calibration file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parseCalibrationFile(buffer.str(), path);
}

}  // namespace hil::calibration
