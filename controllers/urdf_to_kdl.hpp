// URDF -> KDL conversion. Debian ships urdfdom and KDL but no kdl_parser, so this is our own:
// it reads a urdfdom model and builds the KDL::Chain between two named links, with the inertia of
// everything hanging off the chain folded into the chain link it hangs from.
//
// Conventions, so that a KDL frame and a URDF link frame are the same thing:
// - One KDL::Segment per URDF joint on the chain, named after the joint's child link. The
//   segment's tip frame is the child link's frame; its KDL::Joint has the URDF joint's origin and
//   axis expressed in the parent link's frame (KDL moves a segment by its joint *before* f_tip).
// - A segment's inertia is expressed in its tip frame, i.e. the child link's frame.
//
// Everything here runs at configuration time (it allocates and throws), never on the loop.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include <urdf_model/model.h>
#include <urdf_world/types.h>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/rigidbodyinertia.hpp>

#include "controllers/arm_model.hpp"  // ModelError

namespace hil::controllers {

/// Parses URDF text. `source_name` stands for the file in error messages.
/// @throws ModelError "<source_name>: malformed URDF (<urdfdom's reason>)".
[[nodiscard]] urdf::ModelInterfaceSharedPtr parseUrdf(std::string_view urdf_xml,
                                                      std::string_view source_name);

/// The text of a URDF file.
/// @throws ModelError "<path>: URDF file not found" (or unreadable, or empty).
[[nodiscard]] std::string readUrdfFile(const std::string& path);

/// readUrdfFile, then parseUrdf with the path as the source name.
[[nodiscard]] urdf::ModelInterfaceSharedPtr parseUrdfFile(const std::string& path);

/// X_PC of a URDF pose (child in parent).
[[nodiscard]] KDL::Frame toKdlFrame(const urdf::Pose& pose);

/// A URDF <inertial> as a KDL inertia in the link frame: mass [kg], COM [m] and the rotational
/// inertia about the COM [kg m^2] rotated from the <inertial><origin> frame into the link frame.
[[nodiscard]] KDL::RigidBodyInertia toKdlInertia(const urdf::Inertial& inertial);

/// Inertia of `link` and of every link below it, all joints at zero position, in `link`'s frame.
[[nodiscard]] KDL::RigidBodyInertia subtreeInertia(const urdf::Link& link);

struct UrdfChainOptions {
  /// Fold side branches and the subtree beyond the tip into the chain (true), or keep only each
  /// chain link's own <inertial> (false; tests use it to see a mounted hand's contribution).
  bool fold_branch_inertia{true};
};

/// The chain between two links of a URDF, and what KDL::Chain cannot hold.
struct UrdfChain {
  KDL::Chain chain;                      ///< base -> tip, one segment per URDF joint
  std::vector<std::string> link_names;   ///< base first, then each segment's child link
  std::vector<std::string> joint_names;  ///< the moving joints, base to tip
  std::vector<double> q_min;             ///< per moving joint [rad] or [m]; -inf if continuous
  std::vector<double> q_max;             ///< [rad] or [m]; +inf if continuous
  std::vector<double> dq_max;            ///< [rad/s] or [m/s]; +inf if the URDF gives none
  std::vector<double> tau_max;           ///< [Nm] or [N]; +inf if the URDF gives none
  KDL::Frame X_RO;  ///< pose of the base link O in the URDF root link R (through fixed joints)
};

/// Builds the chain `base_link` -> `tip_link`. Revolute, continuous, prismatic and fixed joints
/// may be on the chain; the joints between the URDF root and `base_link` must all be fixed.
/// @throws ModelError "<source_name>: link '<name>' not found" and the like.
[[nodiscard]] UrdfChain urdfToKdlChain(const urdf::ModelInterface& model,
                                       std::string_view source_name, const std::string& base_link,
                                       const std::string& tip_link,
                                       const UrdfChainOptions& options = {});

/// The same dynamics on fewer segments: each fixed segment is folded (its f_tip and inertia) into
/// the moving segment before it, and fixed segments before the first moving joint into the base
/// (that joint is then re-expressed in the base frame; their inertia cannot move and is dropped).
/// The result has one segment per moving joint, so KDL's dynamics solvers do less work, but it
/// has lost the fixed frames: use it for M, C and g, and the full chain for poses and Jacobians.
/// Expects the joints urdfToKdlChain makes (RotAxis, TransAxis, Fixed; unit scale, no offset).
[[nodiscard]] KDL::Chain mergeFixedSegments(const KDL::Chain& chain);

}  // namespace hil::controllers
