#include "hil/engine/human.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "controllers/pose_math.hpp"

namespace hil::engine {
namespace {

Eigen::Matrix3d fromRpy(const scenario::Vec3& rpy) {
  // Fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll) (the URDF convention).
  return (Eigen::AngleAxisd(rpy[2], Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1], Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0], Vector3d::UnitX()))
      .toRotationMatrix();
}

std::array<double, 5> toArray5(const scenario::Vec5& v) { return {v[0], v[1], v[2], v[3], v[4]}; }

/// Index of the last keyframe with t_k <= t (0 if t is before the first); keyframes sorted.
template <typename Keyframe>
std::size_t segment(const std::vector<Keyframe>& k, double t) noexcept {
  const auto it = std::upper_bound(k.begin(), k.end(), t,
                                   [](double value, const Keyframe& f) { return value < f.t; });
  return it == k.begin() ? 0 : static_cast<std::size_t>(it - k.begin()) - 1;
}

double fraction(double t, double t0, double t1) noexcept {
  return t1 > t0 ? std::clamp((t - t0) / (t1 - t0), 0.0, 1.0) : 1.0;
}

}  // namespace

void readMotionFile(const std::filesystem::path& file, std::vector<PalmKeyframe>& palm,
                    std::vector<FlexionKeyframe>& fingers) {
  std::ifstream in(file);
  if (!in) throw MotionFileError(file.string() + ": cannot open the motion file");
  std::string line;
  int number = 0;
  bool header_allowed = true;
  double t_last = -1.0;
  while (std::getline(in, line)) {
    ++number;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    std::vector<double> v;
    std::string token;
    bool numeric = true;
    while (fields >> token) {
      char* end = nullptr;
      const double x = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') {
        numeric = false;
        break;
      }
      v.push_back(x);
    }
    const std::string where = file.string() + ":" + std::to_string(number) + ": ";
    if (!numeric) {
      if (header_allowed) {  // a header line of column names
        header_allowed = false;
        continue;
      }
      throw MotionFileError(where + "'" + token + "' is not a number");
    }
    header_allowed = false;
    if (v.size() != 13) {
      throw MotionFileError(where +
                            "expected 13 columns (t, x, y, z, qx, qy, qz, qw, 5 flexions), found " +
                            std::to_string(v.size()));
    }
    for (double x : v) {
      if (!std::isfinite(x)) throw MotionFileError(where + "a value is not finite");
    }
    if (v[0] <= t_last) throw MotionFileError(where + "times must increase");
    t_last = v[0];
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // w, x, y, z
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      throw MotionFileError(where + "the quaternion is not of unit length");
    }
    PalmKeyframe p;
    p.t = v[0];
    p.X_SH.linear() = q.normalized().toRotationMatrix();
    p.X_SH.translation() = Vector3d(v[1], v[2], v[3]);
    palm.push_back(p);
    FlexionKeyframe f;
    f.t = v[0];
    for (std::size_t i = 0; i < 5; ++i) {
      if (v[8 + i] < 0.0 || v[8 + i] > 1.0) {
        throw MotionFileError(where + "flexion must be in [0, 1]");
      }
      f.flexion[i] = v[8 + i];
    }
    fingers.push_back(f);
  }
  if (palm.empty()) throw MotionFileError(file.string() + ": the motion file has no rows");
}

ModelledHuman::ModelledHuman(const scenario::OperatorSide& script, const Isometry3d& X_SH_start)
    : k_(script.stiffness),
      d_(script.damping),
      k_r_(script.rotational_stiffness),
      d_r_(script.rotational_damping),
      trigger_(script.trigger),
      button_(script.button) {
  if (!script.motion.empty()) {
    readMotionFile(script.motion, palm_, fingers_);
  } else {
    Isometry3d previous = X_SH_start;
    for (const scenario::HandKeyframe& k : script.hand) {
      PalmKeyframe p;
      p.t = k.t;
      switch (k.kind) {
        case scenario::HandKeyframe::Kind::kStart: p.X_SH = X_SH_start; break;
        case scenario::HandKeyframe::Kind::kAbsolute:
          p.X_SH.linear() = fromRpy(k.rpy);
          p.X_SH.translation() = Vector3d(k.xyz[0], k.xyz[1], k.xyz[2]);
          break;
        case scenario::HandKeyframe::Kind::kOffset:
          p.X_SH.linear() = previous.linear();
          p.X_SH.translation() = X_SH_start.translation() + Vector3d(k.xyz[0], k.xyz[1], k.xyz[2]);
          break;
      }
      previous = p.X_SH;
      palm_.push_back(p);
    }
    for (const scenario::FingerKeyframe& k : script.fingers) {
      fingers_.push_back({k.t, toArray5(k.flexion)});
    }
  }
  // Reached from the start pose (and open fingers) when the script begins later than t = 0.
  if (palm_.empty() || palm_.front().t > 0.0) palm_.insert(palm_.begin(), {0.0, X_SH_start});
  if (fingers_.empty() || fingers_.front().t > 0.0) fingers_.insert(fingers_.begin(), {0.0, {}});
}

HumanTarget ModelledHuman::sample(double t) const noexcept {
  HumanTarget target;
  const std::size_t i = segment(palm_, t);
  if (i + 1 < palm_.size()) {
    target.X_SH_d = controllers::interpolate(palm_[i].X_SH, palm_[i + 1].X_SH,
                                             fraction(t, palm_[i].t, palm_[i + 1].t));
  } else {
    target.X_SH_d = palm_[i].X_SH;
  }
  const std::size_t j = segment(fingers_, t);
  if (j + 1 < fingers_.size()) {
    const double s = fraction(t, fingers_[j].t, fingers_[j + 1].t);
    for (std::size_t f = 0; f < 5; ++f) {
      target.flexion[f] = (1.0 - s) * fingers_[j].flexion[f] + s * fingers_[j + 1].flexion[f];
    }
  } else {
    target.flexion = fingers_[j].flexion;
  }
  return target;
}

bool ModelledHuman::triggerHeld(double t) const noexcept {
  for (const auto& held : trigger_) {
    if (t >= held[0] && t < held[1]) return true;
  }
  return false;
}

bool ModelledHuman::buttonHeld(double t) const noexcept {
  for (double press : button_) {
    if (t >= press && t < press + kButtonHoldS) return true;
  }
  return false;
}

HumanWrench ModelledHuman::wrench(const HumanTarget& target, const Isometry3d& X_SH,
                                  const Vector3d& S_v, const Vector3d& S_omega) const noexcept {
  HumanWrench w;
  w.S_f = k_ * (target.X_SH_d.translation() - X_SH.translation()) - d_ * S_v;
  w.S_m = k_r_ * controllers::rotationVector(target.X_SH_d.linear() * X_SH.linear().transpose()) -
          d_r_ * S_omega;
  return w;
}

}  // namespace hil::engine
