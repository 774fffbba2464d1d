#include "hil/cli/inspect.hpp"

#include <urdf_parser/urdf_parser.h>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "controllers/arm_model.hpp"

namespace hil::cli {

namespace {
constexpr std::string_view kBaseSuffix = "panda_link0";

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw controllers::ModelError(path + ": cannot open file");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

void printVector(std::ostream& out, const Eigen::Ref<const Eigen::VectorXd>& v, int precision) {
  out << '[';
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    out << (i ? ", " : "") << std::fixed << std::setprecision(precision) << v[i];
  }
  out << ']';
}
}  // namespace

std::vector<ArmChain> findArms(const std::string& urdf_path) {
  const std::string xml = readFile(urdf_path);
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model) throw controllers::ModelError(urdf_path + ": not a valid URDF");
  std::vector<ArmChain> arms;
  for (const auto& [name, link] : model->links_) {
    if (name.size() < kBaseSuffix.size() ||
        name.compare(name.size() - kBaseSuffix.size(), kBaseSuffix.size(), kBaseSuffix) != 0) {
      continue;
    }
    ArmChain arm;
    arm.prefix = name.substr(0, name.size() - kBaseSuffix.size());
    arm.base_link = name;
    arm.tip_link = model->getLink(arm.prefix + "hand_frame") ? arm.prefix + "hand_frame"
                                                             : arm.prefix + "panda_link8";
    arms.push_back(arm);
  }
  return arms;  // links_ is a std::map: sorted, so the order is stable
}

int inspectFixtures(const std::vector<std::string>& files, const std::string& base,
                    const std::string& tip, std::ostream& out) {
  using controllers::Vector7d;
  // Franka's "ready" pose (the libfranka examples' start pose).
  Vector7d q_ready;
  q_ready << 0.0, -std::numbers::pi / 4, 0.0, -3 * std::numbers::pi / 4, 0.0, std::numbers::pi / 2,
      std::numbers::pi / 4;
  for (const std::string& file : files) {
    std::vector<ArmChain> arms;
    if (!base.empty()) {
      arms.push_back({"", base, tip.empty() ? "panda_link8" : tip});
    } else {
      arms = findArms(file);
      if (!tip.empty()) {
        for (ArmChain& a : arms) a.tip_link = a.prefix + tip;
      }
    }
    out << file << ": " << arms.size() << " arm(s)\n";
    for (const ArmChain& arm : arms) {
      const auto model = controllers::ArmModel::fromFile(file, arm.base_link, arm.tip_link);
      controllers::ArmData data = model.makeData();
      const Eigen::Isometry3d X_OT = model.pose(data, q_ready, model.tipFrame());
      Vector7d tau_g;
      model.gravity(data, q_ready, tau_g);
      controllers::Matrix7d M;
      model.mass(data, q_ready, M);
      out << "  " << arm.base_link << " -> " << arm.tip_link << " (" << model.chainLength()
          << " links)\n";
      out << "    gravity in O [m/s^2]:      ";
      printVector(out, model.gravity_O(), 3);
      out << "\n    tip position at ready [m]: ";
      printVector(out, X_OT.translation(), 4);
      out << "\n    tau_g at ready [Nm]:       ";
      printVector(out, tau_g, 3);
      out << "\n    diag M at ready [kg m^2]:  ";
      printVector(out, M.diagonal(), 4);
      out << "\n    q_max [rad]:               ";
      printVector(out, model.limits().q_max, 4);
      out << '\n';
    }
  }
  return 0;
}

}  // namespace hil::cli
