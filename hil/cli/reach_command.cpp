#include "hil/cli/reach_command.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <ostream>

#include "controllers/arm_model.hpp"
#include "controllers/pose_math.hpp"
#include "hil/util/text.hpp"

namespace hil::cli {
namespace {

using controllers::Isometry3d;
using controllers::Vector3d;
using controllers::Vector6d;
using controllers::Vector7d;

constexpr double kSeatHeight = 0.45;                         // [m] above the floor
constexpr std::array<double, 3> kShoulder{0.0, 0.19, 0.58};  // [m] seat frame
constexpr double kReach = 0.62;                              // [m] shoulder -> palm
constexpr double kDeg = std::numbers::pi / 180.0;

class Random {
 public:
  explicit Random(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {  // splitmix64
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31U);
  }
  double uniform() { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {
    const double u1 = std::max(uniform(), 1e-300);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * uniform());
  }

 private:
  std::uint64_t state_;
};

/// Rotation with hand x along `fingers` and z as near `palm_normal` as orthogonality allows.
Eigen::Matrix3d handFrame(const Vector3d& fingers, const Vector3d& palm_normal) {
  const Vector3d x = fingers.normalized();
  const Vector3d z = (palm_normal - palm_normal.dot(x) * x).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Vector3d randomAxis(Random& r) {
  for (;;) {
    const Vector3d v(r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1));
    if (v.norm() > 1e-3 && v.norm() <= 1.0) return v.normalized();
  }
}

/// Damped least squares with the joints clamped to the limits; tolerances 1 mm and 0.01 rad.
bool solve(const controllers::ArmModel& m, controllers::ArmData& d, controllers::FrameId tip,
           const Isometry3d& target, Vector7d& q) {
  const controllers::JointLimits& lim = m.limits();
  const Vector7d lo = lim.q_min;
  const Vector7d hi = lim.q_max;
  q = q.cwiseMax(lo).cwiseMin(hi);
  double best = std::numeric_limits<double>::infinity();
  int best_at = 0;
  controllers::Jacobian J;
  for (int it = 0; it < 150; ++it) {
    const Isometry3d X = m.pose(d, q, tip);
    Vector6d e;
    e.head<3>() = target.translation() - X.translation();
    e.tail<3>() = controllers::rotationVector(target.linear() * X.linear().transpose());
    const double pos = e.head<3>().norm(), rot = e.tail<3>().norm();
    if (pos < 1e-3 && rot < 1e-2) return true;
    const double err = pos + 0.1 * rot;
    if (err < 0.97 * best) {
      best = err;
      best_at = it;
    } else if (it - best_at > 20) {
      return false;  // no progress: on a limit or out of reach
    }
    e *= std::min({1.0, 0.1 / std::max(pos, 1e-9), 0.3 / std::max(rot, 1e-9)});
    m.zeroJacobian(d, q, tip, J);
    const Eigen::Matrix<double, 6, 6> JJt =
        J * J.transpose() + 1e-4 * Eigen::Matrix<double, 6, 6>::Identity();
    q = (q + J.transpose() * JJt.ldlt().solve(e)).cwiseMax(lo).cwiseMin(hi);
  }
  return false;
}

/// The reach study's seeds (fixtures/tools/reach_study.py), mirrored to the left arm.
std::vector<Vector7d> seeds() {
  const std::array<std::array<double, 7>, 7> right{{{0.0, 0.5, 0.0, -1.8, 0.0, 1.8, 0.0},
                                                    {1.2, 0.5, 0.0, -1.8, 0.0, 1.8, 0.0},
                                                    {-1.2, 0.5, 0.0, -1.8, 0.0, 1.8, 0.0},
                                                    {0.0, -0.5, 0.0, -1.8, 1.5, 1.5, 0.0},
                                                    {0.0, 0.8, 0.0, -1.2, -1.5, 1.5, 1.0},
                                                    {2.0, 0.3, -1.0, -2.0, 0.5, 2.2, -1.0},
                                                    {-2.0, 0.3, 1.0, -2.0, -0.5, 2.2, 1.0}}};
  std::vector<Vector7d> out;
  for (const auto& s : right) {
    Vector7d q = controllers::toVector(s);
    for (int j : {0, 2, 4, 6}) q[j] = -q[j];  // mirror about the x-z plane
    out.push_back(q);
  }
  return out;
}

struct Mount {
  std::string name;
  controllers::ArmModel model;
  controllers::ArmData data;
  controllers::FrameId tip;
  Vector7d last;
  std::size_t reached{0};
};

bool reaches(Mount& m, const Isometry3d& X_WH, const std::vector<Vector7d>& starts) {
  Vector7d q = m.last;
  if (solve(m.model, m.data, m.tip, X_WH, q)) {
    m.last = q;
    return true;
  }
  for (const Vector7d& s : starts) {
    q = s;
    if (solve(m.model, m.data, m.tip, X_WH, q)) {
      m.last = q;
      return true;
    }
  }
  return false;
}

}  // namespace

std::vector<ReachPose> reachPoses(std::size_t count, std::uint64_t seed) {
  Random r(seed);
  const Vector3d shoulder(kShoulder[0], kShoulder[1], kShoulder[2]);
  const std::array<Eigen::Matrix3d, 3> grips{
      handFrame(Vector3d::UnitX(), -Vector3d::UnitZ()),                 // palm down
      handFrame(Vector3d::UnitX(), -Vector3d::UnitY()),                 // palm to the midline
      handFrame(Vector3d::UnitX(), Vector3d(0, -1, -1).normalized())};  // half way
  std::vector<ReachPose> out;
  out.reserve(count);
  const auto extended_count = static_cast<std::size_t>(std::llround(0.15 * double(count)));
  for (std::size_t i = 0; i < count; ++i) {
    ReachPose p;
    p.extended = i % 20 < 3 && extended_count > 0;  // 3 in 20: 15 %, spread through the set
    Vector3d S_p;
    Eigen::Matrix3d R;
    if (p.extended) {
      const double dist = r.uniform(0.55, kReach);
      const double az = r.uniform(-30.0, 100.0) * kDeg, el = r.uniform(-40.0, 60.0) * kDeg;
      const Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      S_p = shoulder + dist * dir;
      R = Eigen::AngleAxisd(r.uniform(-45.0, 45.0) * kDeg, dir).toRotationMatrix() *
          handFrame(dir, -Vector3d::UnitZ());
    } else {
      do {
        S_p =
            Vector3d(0.38 + 0.07 * r.normal(), 0.15 + 0.09 * r.normal(), 0.30 + 0.07 * r.normal());
      } while ((S_p - shoulder).norm() > kReach);
      const auto grip = static_cast<std::size_t>(r.uniform() * 3.0) % 3;
      R = Eigen::AngleAxisd(15.0 * kDeg * r.normal(), randomAxis(r)).toRotationMatrix() *
          grips[grip];
    }
    p.X_WH.linear() = R;
    p.X_WH.translation() = S_p + Vector3d(0, 0, kSeatHeight);
    out.push_back(p);
  }
  return out;
}

int reachCommand(const ReachOptions& o, std::ostream& out, std::ostream& err) {
  std::vector<Mount> mounts;
  try {
    for (const auto& [name, path] :
         {std::pair{"initial", o.initial_urdf}, std::pair{"optimized", o.optimized_urdf}}) {
      auto model = controllers::ArmModel::fromFile(path, "world", "left_hand_frame");
      auto data = model.makeData();
      const controllers::FrameId tip = model.tipFrame();
      mounts.push_back({name, std::move(model), std::move(data), tip, seeds().front(), 0});
    }
  } catch (const std::exception& e) {
    err << "hil: reach: " << e.what() << '\n';
    return 2;
  }
  const std::vector<Vector7d> starts = seeds();
  if (!o.pose.empty()) {
    if (o.pose.size() != 7) {
      err << "hil: reach: --pose takes x y z qx qy qz qw\n";
      return 2;
    }
    Isometry3d X = Isometry3d::Identity();
    const Eigen::Quaterniond q(o.pose[6], o.pose[3], o.pose[4], o.pose[5]);
    if (std::abs(q.norm() - 1.0) > 1e-3) {
      err << "hil: reach: --pose: the quaternion is not of unit length\n";
      return 2;
    }
    X.linear() = q.normalized().toRotationMatrix();
    X.translation() = Vector3d(o.pose[0], o.pose[1], o.pose[2]);
    for (Mount& m : mounts)
      out << m.name << ": " << (reaches(m, X, starts) ? "reached" : "missed") << '\n';
    return 0;
  }
  const std::vector<ReachPose> poses = reachPoses(o.poses, o.seed);
  std::size_t extended = 0;
  for (const ReachPose& p : poses) {
    extended += p.extended ? 1 : 0;
    for (Mount& m : mounts) m.reached += reaches(m, p.X_WH, starts) ? 1 : 0;
  }
  out << "Operator arm workspace (paper, Table I): " << poses.size() << " seated left-hand poses ("
      << poses.size() - extended << " in front, " << extended << " with the arm extended; seed "
      << o.seed << ")\n";
  out << "mounting     reached  missed  reached %   paper: reached  missed  reached %\n";
  // Table I as printed (its percentages are the paper's: 1795 / 2959 is 60.66 %).
  const std::array<std::array<int, 2>, 2> paper{{{1795, 1164}, {2848, 111}}};
  const std::array<double, 2> paper_pct{60.6, 96.3};
  for (std::size_t i = 0; i < mounts.size(); ++i) {
    const Mount& m = mounts[i];
    const double pct = poses.empty() ? 0.0 : 100.0 * double(m.reached) / double(poses.size());
    char line[160];
    std::snprintf(line, sizeof line, "%-10s %9zu %7zu %9.1f %%  %14d %7d %9.1f %%\n",
                  m.name.c_str(), m.reached, poses.size() - m.reached, pct, paper[i][0],
                  paper[i][1], paper_pct[i]);
    out << line;
  }
  return 0;
}

}  // namespace hil::cli
