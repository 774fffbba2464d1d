// World files (fixtures/worlds/*.yaml) -> WorldDescription. Every error names
// file:line:column of the offending node (YAML::Mark is 0-based; we print 1-based, as editors do).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "drivers/sim/world.hpp"

namespace hil::sim {

namespace {

class Parser {
 public:
  Parser(std::string_view source, std::string base_dir)
      : source_(source), base_dir_(std::move(base_dir)) {}

  [[noreturn]] void fail(const YAML::Node& node, const std::string& what) const {
    const YAML::Mark m = node.Mark();
    if (m.is_null()) throw WorldError(source_ + ": " + what);
    throw WorldError(source_ + ":" + std::to_string(m.line + 1) + ":" +
                     std::to_string(m.column + 1) + ": " + what);
  }

  // yaml-cpp reads .nan and .inf as numbers; no quantity of a world is either (a NaN angle
  // is a NaN rotation, a NaN iteration count undefined behaviour when cast).
  double number(const YAML::Node& node, const std::string& key) const {
    double v = 0.0;
    try {
      v = node.as<double>();
    } catch (const YAML::Exception&) {
      fail(node, "'" + key + "' must be a number");
    }
    if (!std::isfinite(v)) fail(node, "'" + key + "' must be a finite number");
    return v;
  }

  // yaml-cpp's as<std::string>() throws its own exception for a list, a map or nothing (a
  // YAML::Exception, not a WorldError); every value a world names (keys, paths, names, shapes)
  // is a scalar.
  std::string text(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + " must be text");
    return node.Scalar();
  }

  Vector3d vector3(const YAML::Node& node, const std::string& key) const {
    if (!node.IsSequence() || node.size() != 3) fail(node, "'" + key + "' must be [x, y, z]");
    return {number(node[0], key), number(node[1], key), number(node[2], key)};
  }

  Isometry3d pose(const YAML::Node& map, const std::string& where) const {
    Isometry3d X = Isometry3d::Identity();
    if (const YAML::Node xyz = map["xyz"]) X.translation() = vector3(xyz, where + ".xyz");
    if (const YAML::Node rpy = map["rpy"]) {
      const Vector3d r = vector3(rpy, where + ".rpy");
      // URDF's convention: fixed axes roll about x, then pitch about y, then yaw about z.
      X.linear() = (Eigen::AngleAxisd(r.z(), Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(r.y(), Vector3d::UnitY()) *
                    Eigen::AngleAxisd(r.x(), Vector3d::UnitX()))
                       .toRotationMatrix();
    }
    return X;
  }

  void checkKeys(const YAML::Node& map, std::initializer_list<std::string_view> allowed) const {
    for (const auto& kv : map) {
      const std::string key = text(kv.first, "a key");
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
        fail(kv.first, "unknown key '" + key + "'");
      }
    }
  }

  SurfaceParameters surface(const YAML::Node& map, SurfaceParameters s) const {
    if (const YAML::Node n = map["friction"]) s.friction = nonNegative(n, "friction");
    if (const YAML::Node n = map["restitution"]) s.restitution = nonNegative(n, "restitution");
    if (const YAML::Node n = map["rolling_friction"]) {
      s.rolling_friction = nonNegative(n, "rolling_friction");
    }
    if (const YAML::Node n = map["spinning_friction"]) {
      s.spinning_friction = nonNegative(n, "spinning_friction");
    }
    if (const YAML::Node n = map["contact_stiffness"]) {
      s.contact_stiffness = nonNegative(n, "contact_stiffness");
    }
    if (const YAML::Node n = map["contact_damping"]) {
      s.contact_damping = nonNegative(n, "contact_damping");
    }
    return s;
  }

  double nonNegative(const YAML::Node& n, const std::string& key) const {
    const double v = number(n, key);
    if (!(v >= 0.0)) fail(n, "'" + key + "' must not be negative");
    return v;
  }

  std::string resolve(const std::string& path) const {
    const std::filesystem::path p(path);
    if (p.is_absolute() || base_dir_.empty()) return p.lexically_normal().string();
    return (std::filesystem::path(base_dir_) / p).lexically_normal().string();
  }

  WorldDescription parse(std::string_view text) const {
    YAML::Node root;
    try {
      root = YAML::Load(std::string(text));
    } catch (const YAML::ParserException& e) {
      throw WorldError(source_ + ":" + std::to_string(e.mark.line + 1) + ":" +
                       std::to_string(e.mark.column + 1) + ": " + e.msg);
    }
    if (!root.IsMap()) fail(root, "a world file is a map (gravity, solver, assemblies, objects)");
    checkKeys(root, {"gravity", "solver", "assemblies", "objects"});
    WorldDescription d;
    d.source = source_;
    if (const YAML::Node g = root["gravity"]) d.gravity_W = vector3(g, "gravity");
    if (const YAML::Node s = root["solver"]) parseSolver(s, d.solver);
    if (const YAML::Node list = root["assemblies"]) {
      if (!list.IsSequence()) fail(list, "'assemblies' must be a list");
      for (const YAML::Node& a : list) d.assemblies.push_back(parseAssembly(a));
    }
    if (const YAML::Node list = root["objects"]) {
      if (!list.IsSequence()) fail(list, "'objects' must be a list");
      for (const YAML::Node& o : list) {
        d.objects.push_back(parseObject(o));
        // Scenarios name objects without a station: a name is one object in both worlds.
        for (std::size_t i = 0; i + 1 < d.objects.size(); ++i) {
          if (d.objects[i].name == d.objects.back().name) {
            fail(o["name"], "object name '" + d.objects.back().name + "' is used twice");
          }
        }
      }
    }
    return d;
  }

  /// `station: operator|avatar`. An assembly named after a station is that station's: the bench
  /// finds the station's arms by that name, so a `station:` naming the other one contradicts it.
  std::optional<Station> station(const YAML::Node& map, const std::string& assembly_name) const {
    const YAML::Node n = map["station"];
    if (!n) return std::nullopt;
    const std::string v = n.IsScalar() ? n.as<std::string>() : "";
    Station st{};
    if (v == "operator") {
      st = Station::kOperator;
    } else if (v == "avatar") {
      st = Station::kAvatar;
    } else {
      fail(n, "'station' must be operator or avatar");
    }
    for (const Station named : {Station::kOperator, Station::kAvatar}) {
      if (assembly_name == toString(named) && st != named) {
        fail(n, "the assembly '" + assembly_name + "' is the " + toString(named) +
                    " station's (the bench finds its arms by that name), but 'station' says " + v +
                    ": rename the assembly or drop the key");
      }
    }
    return st;
  }

  void parseSolver(const YAML::Node& s, SolverParameters& p) const {
    if (!s.IsMap()) fail(s, "'solver' must be a map");
    checkKeys(s, {"iterations", "erp", "contact_erp", "friction_erp", "cfm", "split_impulse",
                  "split_impulse_penetration_threshold", "collision_margin", "self_collision"});
    if (const YAML::Node n = s["iterations"]) {
      const double it = number(n, "iterations");
      if (it < 1 || it > 1000 || it != static_cast<int>(it)) fail(n, "'iterations': 1..1000");
      p.iterations = static_cast<int>(it);
    }
    if (const YAML::Node n = s["erp"]) p.erp = nonNegative(n, "erp");
    if (const YAML::Node n = s["contact_erp"]) p.contact_erp = nonNegative(n, "contact_erp");
    if (const YAML::Node n = s["friction_erp"]) p.friction_erp = nonNegative(n, "friction_erp");
    if (const YAML::Node n = s["cfm"]) p.cfm = nonNegative(n, "cfm");
    if (const YAML::Node n = s["split_impulse"]) p.split_impulse = boolean(n, "split_impulse");
    if (const YAML::Node n = s["split_impulse_penetration_threshold"]) {
      p.split_impulse_penetration_threshold = number(n, "split_impulse_penetration_threshold");
    }
    if (const YAML::Node n = s["collision_margin"]) {
      p.collision_margin = nonNegative(n, "collision_margin");
    }
    if (const YAML::Node n = s["self_collision"]) p.self_collision = boolean(n, "self_collision");
  }

  bool boolean(const YAML::Node& n, const std::string& key) const {
    try {
      return n.as<bool>();
    } catch (const YAML::Exception&) {
      fail(n, "'" + key + "' must be true or false");
    }
  }

  AssemblyDescription parseAssembly(const YAML::Node& a) const {
    if (!a.IsMap()) fail(a, "an assembly is a map with 'urdf'");
    checkKeys(a, {"urdf", "name", "xyz", "rpy", "initial_q", "friction", "restitution",
                  "rolling_friction", "spinning_friction", "contact_stiffness", "contact_damping",
                  "station"});
    AssemblyDescription d;
    const YAML::Node urdf = a["urdf"];
    if (!urdf) fail(a, "assembly without 'urdf'");
    d.urdf_path = resolve(text(urdf, "'urdf'"));
    // The error_code form: a name too long for the file system is an error here, not an
    // exception of std::filesystem's.
    std::error_code ec;
    if (!std::filesystem::exists(d.urdf_path, ec)) {
      fail(urdf, "no such URDF '" + d.urdf_path + "'" + (ec ? " (" + ec.message() + ")" : ""));
    }
    if (const YAML::Node n = a["name"]) d.name = text(n, "'name'");
    d.station = station(a, d.name);
    d.X_WR = pose(a, "assembly");
    d.surface = surface(a, d.surface);
    if (const YAML::Node q = a["initial_q"]) {
      if (!q.IsMap()) fail(q, "'initial_q' maps an arm prefix (\"right_\") to 7 angles [rad]");
      for (const auto& kv : q) {
        if (!kv.second.IsSequence() || kv.second.size() != 7) {
          fail(kv.second, "initial_q needs 7 joint angles [rad]");
        }
        Vector7d v;
        for (int i = 0; i < 7; ++i) {
          v[i] = number(kv.second[static_cast<std::size_t>(i)], "initial_q");
        }
        std::string prefix = text(kv.first, "an initial_q key");
        if (prefix == "none") prefix.clear();
        d.initial_q.emplace_back(prefix, v);
      }
    }
    return d;
  }

  ObjectDescription parseObject(const YAML::Node& o) const {
    if (!o.IsMap()) fail(o, "an object is a map with 'name' and 'shape'");
    checkKeys(o, {"name", "shape", "size", "hole", "radius", "length", "mass", "xyz", "rpy",
                  "friction", "restitution", "rolling_friction", "spinning_friction",
                  "contact_stiffness", "contact_damping", "station"});
    ObjectDescription d;
    const YAML::Node name = o["name"];
    if (!name) fail(o, "object without 'name'");
    d.name = text(name, "'name'");
    const YAML::Node shape = o["shape"];
    if (!shape) fail(o, "object '" + d.name + "' without 'shape'");
    const std::string kind = text(shape, "'shape'");
    auto positive = [&](const char* key) {
      const YAML::Node n = o[key];
      if (!n) fail(o, "object '" + d.name + "' needs '" + key + "'");
      const double v = number(n, key);
      if (!(v > 0.0)) fail(n, std::string("'") + key + "' must be positive");
      return v;
    };
    if (kind == "box") {
      d.shape = ShapeKind::kBox;
      const YAML::Node size = o["size"];
      if (!size) fail(o, "box '" + d.name + "' needs 'size: [x, y, z]' (full extents, m)");
      d.size = vector3(size, "size");
      if (!(d.size.minCoeff() > 0.0)) fail(size, "box extents must be positive");
      if (const YAML::Node hole = o["hole"]) {
        const Vector3d h = vector3(hole, "hole");  // [x, y, 0]: a through-hole along z
        if (!(h.x() > 0.0 && h.y() > 0.0 && h.x() < d.size.x() && h.y() < d.size.y())) {
          fail(hole, "the hole [x, y, 0] must be positive and smaller than the box in x and y");
        }
        d.hole = h.head<2>();
      }
    } else if (kind == "cylinder") {
      d.shape = ShapeKind::kCylinder;
      d.size = Vector3d(positive("radius"), positive("length"), 0.0);
    } else if (kind == "sphere") {
      d.shape = ShapeKind::kSphere;
      d.size = Vector3d(positive("radius"), 0.0, 0.0);
    } else {
      fail(shape, "unknown shape '" + kind + "' (box, cylinder, sphere)");
    }
    if (const YAML::Node m = o["mass"]) d.mass = nonNegative(m, "mass");
    d.station = station(o, "");
    d.X_WB = pose(o, "object");
    d.surface = surface(o, d.surface);
    return d;
  }

 private:
  std::string source_;
  std::string base_dir_;
};

}  // namespace

const char* toString(Station station) noexcept {
  return station == Station::kOperator ? "operator" : "avatar";
}

Station stationOf(const AssemblyDescription& assembly) noexcept {
  if (assembly.station) return *assembly.station;
  return assembly.name == toString(Station::kOperator) ? Station::kOperator : Station::kAvatar;
}

Station stationOf(const ObjectDescription& object) noexcept {
  return object.station.value_or(Station::kAvatar);
}

WorldDescription stationWorld(const WorldDescription& description, Station station) {
  WorldDescription d;
  d.source = description.source + " (" + toString(station) + " station)";
  d.gravity_W = description.gravity_W;
  d.solver = description.solver;
  for (const AssemblyDescription& a : description.assemblies) {
    if (stationOf(a) == station) d.assemblies.push_back(a);
  }
  for (const ObjectDescription& o : description.objects) {
    if (stationOf(o) == station) d.objects.push_back(o);
  }
  return d;
}

WorldDescription parseWorldDescription(std::string_view yaml, std::string_view source_name,
                                       const std::string& base_dir) {
  return Parser(source_name, base_dir).parse(yaml);
}

WorldDescription loadWorldFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw WorldError(path + ": cannot open world file");
  std::stringstream text;
  text << in.rdbuf();
  return parseWorldDescription(text.str(), path,
                               std::filesystem::path(path).parent_path().string());
}

}  // namespace hil::sim
