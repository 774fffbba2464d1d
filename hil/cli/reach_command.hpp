// `hil reach`: the paper's operator arm workspace analysis (Table I) as a command. For a set of
// seated left-hand poses it asks, per operator-arm mounting (the initial one, motivated by the
// avatar, and the optimized one), whether inverse kinematics of the left Panda chain finds a
// configuration within the joint limits that puts the palm centre there: reached or missed.
//
// The paper captured 2959 poses of a seated person's left wrist with a VR tracker ("most of the
// poses are directly in front of the person, ... in addition hand poses with a fully extended
// arm"); we have no capture, so the set is generated (reachPoses(), documented there) with that
// count, the same mix, and a seed: the same seed gives the same set on every machine.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "controllers/types.hpp"

namespace hil::cli {

struct ReachOptions {
  std::string initial_urdf{"fixtures/urdf/operator_initial.urdf"};
  std::string optimized_urdf{"fixtures/urdf/operator_optimized.urdf"};
  std::size_t poses{2959};  ///< the paper's count
  std::uint64_t seed{1};
  /// One pose instead of the set (x y z [m] and qx qy qz qw in the station frame): reached or
  /// missed per mounting.
  std::vector<double> pose;
};

/// A generated left-hand pose, palm-centre frame (x fingers, z palm normal) in the operator
/// station's world frame (floor, x forward from the seated person, z up).
struct ReachPose {
  controllers::Isometry3d X_WH{controllers::Isometry3d::Identity()};
  bool extended{false};  ///< one of the fully extended arm's poses
};

/// The seated person's pose set:
///  - the seat surface 0.45 m above the floor, the left shoulder (acromion) 0.58 m above it and
///    0.19 m left of the midline, at x = 0 (fixtures/tools/make_urdf.py's estimates);
///  - 85 % manipulation poses in front of the person: palm centres normally distributed about
///    (0.38, 0.15, 0.30) m from the seat origin (forward, left, up) with sigma (0.07, 0.09,
///    0.07) m, kept within 0.62 m of the shoulder (the arm's reach to the palm centre, an
///    estimate); the hand palm down, palm facing the midline or half way between (a third
///    each), fingers forward, turned by a random rotation of N(0, 15 deg) about a random axis;
///  - 15 % with the arm extended: 0.55 .. 0.62 m from the shoulder, azimuth -30 .. 100 deg from
///    forward toward the left, elevation -40 .. 60 deg; fingers along the arm, palm down
///    rolled by -45 .. 45 deg about the fingers.
/// Random numbers: splitmix64 of the seed, uniforms from its top 53 bits, normals by
/// Box-Muller, so the set does not depend on a standard library's distributions.
[[nodiscard]] std::vector<ReachPose> reachPoses(std::size_t count, std::uint64_t seed);

/// 0 done, 2 bad input (a URDF that cannot be read, a malformed --pose).
[[nodiscard]] int reachCommand(const ReachOptions& options, std::ostream& out, std::ostream& err);

}  // namespace hil::cli
