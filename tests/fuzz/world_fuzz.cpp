// libFuzzer target over the world file parser (parseWorldDescription, drivers/sim/world.hpp)
// from a memory buffer. Relative URDF paths resolve against fixtures/worlds/ of the source tree,
// so the seeds' assemblies (../urdf/*.urdf) are found; the parser only checks that the file
// exists and never reads it. Build and run: tests/fuzz/README.md.
//
// Checks beyond "no crash, no out-of-bounds access, no UB" (ASan/UBSan report those):
//   - the only exception is WorldError, its message "fuzz.yaml:LINE:COLUMN: what" or
//     "fuzz.yaml: what" (world.hpp's promise, which the engine relies on: it catches WorldError);
//   - an accepted description holds finite numbers only: gravity, poses, initial angles, solver
//     settings, sizes, masses and surface parameters;
//   - every rotation is orthonormal with determinant +1 (rpy must never yield a NaN matrix);
//   - shapes: box extents > 0 and a hole, if any, positive and inside the box's x and y;
//     cylinder radius and length > 0; sphere radius > 0; masses and surface parameters >= 0;
//     solver iterations in 1..1000; every assembly's URDF path non-empty.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>

#include "drivers/sim/world.hpp"
#include "tests/fuzz/fuzz_checks.hpp"

namespace sim = hil::sim;

using hil::fuzz::check;

namespace {

bool finite(const Eigen::MatrixXd& m) { return m.allFinite(); }

void checkPose(const sim::Isometry3d& X) {
  check(finite(X.matrix()));
  const Eigen::Matrix3d R = X.linear();
  check((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
  check(std::abs(R.determinant() - 1.0) < 1e-9);
}

void checkSurface(const sim::SurfaceParameters& s) {
  for (const double v : {s.friction, s.restitution, s.rolling_friction, s.spinning_friction,
                         s.contact_stiffness, s.contact_damping}) {
    check(std::isfinite(v) && v >= 0.0);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  sim::WorldDescription d;
  try {
    d = sim::parseWorldDescription(text, "fuzz.yaml", HIL_FUZZ_WORLD_DIR);
  } catch (const sim::WorldError& e) {
    hil::fuzz::checkPositionedMessage(e.what(), "fuzz.yaml", true);
    return 0;
  } catch (const std::exception& e) {
    // Anything else escapes the engine's handler (it catches WorldError).
    std::fprintf(stderr, "unexpected exception: %s\n", e.what());
    std::abort();
  }
  check(d.source == "fuzz.yaml");
  check(finite(d.gravity_W));
  const sim::SolverParameters& s = d.solver;
  check(s.iterations >= 1 && s.iterations <= 1000);
  for (const double v : {s.erp, s.contact_erp, s.friction_erp, s.cfm, s.collision_margin}) {
    check(std::isfinite(v) && v >= 0.0);
  }
  check(std::isfinite(s.split_impulse_penetration_threshold));
  for (const sim::AssemblyDescription& a : d.assemblies) {
    check(!a.urdf_path.empty());
    checkPose(a.X_WR);
    checkSurface(a.surface);
    for (const auto& [prefix, q] : a.initial_q) check(finite(q));
  }
  for (const sim::ObjectDescription& o : d.objects) {
    checkPose(o.X_WB);
    checkSurface(o.surface);
    check(std::isfinite(o.mass) && o.mass >= 0.0);
    check(finite(o.size) && finite(o.hole));
    switch (o.shape) {
      case sim::ShapeKind::kBox:
        check(o.size.minCoeff() > 0.0);
        if (!o.hole.isZero()) {
          check(o.hole.x() > 0.0 && o.hole.y() > 0.0 && o.hole.x() < o.size.x() &&
                o.hole.y() < o.size.y());
        }
        break;
      case sim::ShapeKind::kCylinder: check(o.size.x() > 0.0 && o.size.y() > 0.0); break;
      case sim::ShapeKind::kSphere: check(o.size.x() > 0.0); break;
    }
  }
  return 0;
}
