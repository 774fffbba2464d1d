// The Panda's joint frames from Craig's DH table (libfranka.md 5): a reference for frames that
// owes nothing to the URDF or to ArmModel.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace hil::test {

/// Craig's DH transform of one link: RotX(alpha) TransX(a) RotZ(theta) TransZ(d).
inline Eigen::Matrix4d dh(double a, double d, double alpha, double theta) {
  const double ca = std::cos(alpha), sa = std::sin(alpha), ct = std::cos(theta),
               st = std::sin(theta);
  Eigen::Matrix4d T;
  T << ct, -st, 0, a, st * ca, ct * ca, -sa, -d * sa, st * sa, ct * sa, ca, d * ca, 0, 0, 0, 1;
  return T;
}

/// O_T_Jk, k = 1..7 the joint frames, 8 the flange (0.107 m along frame 7's z).
inline Eigen::Matrix4d pandaFrameByDh(const std::array<double, 7>& q, int k) {
  const double pi = std::numbers::pi;
  const std::array<std::array<double, 3>, 7> table{{{0, 0.333, 0},
                                                    {0, 0, -pi / 2},
                                                    {0, 0.316, pi / 2},
                                                    {0.0825, 0, pi / 2},
                                                    {-0.0825, 0.384, -pi / 2},
                                                    {0, 0, pi / 2},
                                                    {0.088, 0, pi / 2}}};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (std::size_t i = 0; i < static_cast<std::size_t>(std::min(k, 7)); ++i) {
    T = T * dh(table[i][0], table[i][1], table[i][2], q[i]);
  }
  return k == 8 ? Eigen::Matrix4d(T * dh(0, 0.107, 0, 0)) : T;
}

}  // namespace hil::test
