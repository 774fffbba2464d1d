#include "controllers/urdf_to_kdl.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <utility>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>
#include <Eigen/Core>
#include <kdl/joint.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>

namespace hil::controllers {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] void fail(std::string_view source, const std::string& what) {
  std::string message(source);
  message += ": ";
  message += what;
  throw ModelError(message);
}

std::string named(std::string_view name) {
  std::string out("'");
  out += name;
  out += '\'';
  return out;
}

// urdfdom reports why a parse failed only through console_bridge, and parseURDF() returns a null
// model. While we parse, this handler keeps the error lines (for the ModelError) and passes
// everything else on to whichever handler was installed before. console_bridge has one global
// handler and one "previous" slot, so two parses at once would restore each other's handlers
// (and leave a dead one installed): the caller holds parseMutex() around the capture's lifetime.
class ParseLogCapture final : public console_bridge::OutputHandler {
 public:
  ParseLogCapture() : previous_(console_bridge::getOutputHandler()) {
    console_bridge::useOutputHandler(this);
  }
  ~ParseLogCapture() override { console_bridge::restorePreviousOutputHandler(); }
  ParseLogCapture(const ParseLogCapture&) = delete;
  ParseLogCapture& operator=(const ParseLogCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename,
           int line) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      add(text);
    } else if (previous_ != nullptr) {
      previous_->log(text, level, filename, line);
    }
  }
  void add(std::string_view text) {
    if (!errors_.empty()) errors_ += "; ";
    errors_ += text;
  }
  [[nodiscard]] const std::string& errors() const { return errors_; }

 private:
  console_bridge::OutputHandler* previous_;
  std::string errors_;
};

const char* jointTypeName(const urdf::Joint& joint) {
  switch (joint.type) {
    case urdf::Joint::REVOLUTE: return "revolute";
    case urdf::Joint::CONTINUOUS: return "continuous";
    case urdf::Joint::PRISMATIC: return "prismatic";
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    case urdf::Joint::FIXED: return "fixed";
    case urdf::Joint::UNKNOWN: break;
  }
  return "of unknown type";
}

// The link's own <inertial>, checked: a negative or non-finite mass would make M(q) indefinite
// and fail far from its cause.
KDL::RigidBodyInertia ownInertia(const urdf::Link& link, std::string_view source) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();  // a frame-only link (flange, TCP)
  const urdf::Inertial& in = *link.inertial;
  const double values[] = {in.mass, in.ixx, in.ixy, in.ixz, in.iyy, in.iyz, in.izz};
  if (!std::all_of(std::begin(values), std::end(values),
                   [](double v) { return std::isfinite(v); })) {
    fail(source, "link " + named(link.name) + " has a non-finite inertial");
  }
  if (in.mass < 0.0) fail(source, "link " + named(link.name) + " has a negative mass");
  return toKdlInertia(in);
}

const urdf::Link* childLink(const urdf::Link& link, const std::string& child_name) {
  for (const urdf::LinkSharedPtr& child : link.child_links) {
    if (child && child->name == child_name) return child.get();
  }
  return nullptr;
}

// Inertia of `link` plus everything rigidly hanging below it at zero joint position, except the
// subtree that starts at the child `skip_child` (the next link on the chain; empty: skip none).
// Expressed in `link`'s frame. Sums are taken in one frame, so KDL's RigidBodyInertia addition
// applies the parallel-axis theorem for us.
KDL::RigidBodyInertia inertiaHangingFrom(const urdf::Link& link, const std::string& skip_child,
                                         std::string_view source) {
  KDL::RigidBodyInertia I_L = ownInertia(link, source);
  for (const urdf::JointSharedPtr& joint : link.child_joints) {
    if (!joint || joint->child_link_name == skip_child) continue;
    const urdf::Link* child = childLink(link, joint->child_link_name);
    if (child == nullptr) continue;  // urdfdom links every joint's child; defensive only
    // At zero position every URDF joint type leaves the child at its joint origin.
    const KDL::Frame X_LC = toKdlFrame(joint->parent_to_joint_origin_transform);
    I_L = I_L + X_LC * inertiaHangingFrom(*child, std::string(), source);
  }
  return I_L;
}

KDL::Joint toKdlJoint(const urdf::Joint& joint, const KDL::Frame& X_PJ, std::string_view source) {
  switch (joint.type) {
    case urdf::Joint::FIXED: return KDL::Joint(joint.name, KDL::Joint::Fixed);
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
    case urdf::Joint::PRISMATIC: {
      const KDL::Vector axis_J(joint.axis.x, joint.axis.y, joint.axis.z);
      const double norm = axis_J.Norm();
      if (!(norm > 1e-9) || !std::isfinite(norm)) {
        fail(source, "joint " + named(joint.name) + " has a zero or invalid axis");
      }
      // KDL moves a segment by its joint before f_tip, so the joint's origin and axis are given
      // in the parent link's frame: the URDF joint frame's origin and its axis rotated by X_PJ.
      const KDL::Vector axis_P = X_PJ.M * (axis_J / norm);
      const auto type =
          joint.type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis;
      return KDL::Joint(joint.name, X_PJ.p, axis_P, type);
    }
    case urdf::Joint::FLOATING:
    case urdf::Joint::PLANAR:
    case urdf::Joint::UNKNOWN: break;
  }
  fail(source, "joint " + named(joint.name) + " on the chain is " + jointTypeName(joint) +
                   "; only revolute, continuous, prismatic and fixed joints are supported");
}

}  // namespace

urdf::ModelInterfaceSharedPtr parseUrdf(std::string_view urdf_xml, std::string_view source_name) {
  urdf::ModelInterfaceSharedPtr model;
  std::string reason;
  {
    // Not thread-safe: the capture swaps console_bridge's process-wide log handler. Models are
    // built during configuration, on one thread (controllers hold no threads or locks).
    ParseLogCapture capture;
    try {
      model = urdf::parseURDF(std::string(urdf_xml));
    } catch (const std::exception& e) {  // urdfdom catches its own, but do not rely on it
      capture.add(e.what());
      model.reset();
    }
    reason = capture.errors();
  }
  if (!model) {
    fail(source_name, "malformed URDF (" +
                          (reason.empty() ? std::string("urdfdom gave no reason") : reason) + ")");
  }
  return model;
}

std::string readUrdfFile(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) fail(path, "URDF file not found");
  if (!std::filesystem::is_regular_file(status)) fail(path, "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the URDF file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) fail(path, "cannot read the URDF file");
  // An empty file reaches here with nothing read; parseUrdf calls that malformed.
  return std::move(text).str();
}

urdf::ModelInterfaceSharedPtr parseUrdfFile(const std::string& path) {
  return parseUrdf(readUrdfFile(path), path);
}

KDL::Frame toKdlFrame(const urdf::Pose& pose) {
  const urdf::Rotation& r = pose.rotation;
  const urdf::Vector3& p = pose.position;
  return KDL::Frame(KDL::Rotation::Quaternion(r.x, r.y, r.z, r.w), KDL::Vector(p.x, p.y, p.z));
}

KDL::RigidBodyInertia toKdlInertia(const urdf::Inertial& inertial) {
  // URDF gives the tensor about the COM in the axes of the <inertial><origin> frame I; KDL wants
  // it about the COM in the link frame L's axes: I_L = R_LI I_I R_LI^T.
  const KDL::Frame X_LI = toKdlFrame(inertial.origin);
  Eigen::Matrix3d I_I;
  I_I << inertial.ixx, inertial.ixy, inertial.ixz,  //
      inertial.ixy, inertial.iyy, inertial.iyz,     //
      inertial.ixz, inertial.iyz, inertial.izz;
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> R_LI(X_LI.M.data);
  const Eigen::Matrix3d I_L = R_LI * I_I * R_LI.transpose();
  // Average the off-diagonal pairs so rounding cannot make the stored tensor asymmetric.
  const KDL::RotationalInertia I_com_L(I_L(0, 0), I_L(1, 1), I_L(2, 2),
                                       0.5 * (I_L(0, 1) + I_L(1, 0)), 0.5 * (I_L(0, 2) + I_L(2, 0)),
                                       0.5 * (I_L(1, 2) + I_L(2, 1)));
  return KDL::RigidBodyInertia(inertial.mass, X_LI.p, I_com_L);
}

KDL::RigidBodyInertia subtreeInertia(const urdf::Link& link) {
  return inertiaHangingFrom(link, std::string(), link.name);
}

UrdfChain urdfToKdlChain(const urdf::ModelInterface& model, std::string_view source_name,
                         const std::string& base_link, const std::string& tip_link,
                         const UrdfChainOptions& options) {
  const urdf::LinkConstSharedPtr base = model.getLink(base_link);
  if (!base) fail(source_name, "link " + named(base_link) + " not found");
  const urdf::LinkConstSharedPtr tip = model.getLink(tip_link);
  if (!tip) fail(source_name, "link " + named(tip_link) + " not found");

  // The joints from base to tip: walk up from the tip, which must reach the base.
  std::vector<urdf::JointConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr link = tip; link != base; link = link->getParent()) {
    if (!link->parent_joint || !link->getParent()) {
      fail(source_name, "link " + named(tip_link) + " is not below link " + named(base_link));
    }
    path.push_back(link->parent_joint);
  }
  std::reverse(path.begin(), path.end());

  UrdfChain out;

  // O in the root R: gravity is defined in the root, and only fixed joints carry it rigidly.
  for (urdf::LinkConstSharedPtr link = base; link->parent_joint; link = link->getParent()) {
    const urdf::Joint& joint = *link->parent_joint;
    if (joint.type != urdf::Joint::FIXED) {
      const urdf::LinkConstSharedPtr root = model.getRoot();
      fail(source_name, "joint " + named(joint.name) + " between the root link " +
                            named(root ? root->name : std::string("?")) + " and the base link " +
                            named(base_link) + " is " + jointTypeName(joint) +
                            "; it must be fixed");
    }
    out.X_RO = toKdlFrame(joint.parent_to_joint_origin_transform) * out.X_RO;
    if (!link->getParent()) break;
  }

  out.link_names.push_back(base->name);
  for (std::size_t i = 0; i < path.size(); ++i) {
    const urdf::Joint& joint = *path[i];
    if (joint.mimic && joint.type != urdf::Joint::FIXED) {
      fail(source_name,
           "joint " + named(joint.name) +
               " on the chain mimics another joint; a chain joint must be independent");
    }
    const urdf::LinkConstSharedPtr child = model.getLink(joint.child_link_name);
    const KDL::Frame X_PJ = toKdlFrame(joint.parent_to_joint_origin_transform);
    const KDL::Joint kdl_joint = toKdlJoint(joint, X_PJ, source_name);
    const std::string next_on_chain =
        i + 1 < path.size() ? path[i + 1]->child_link_name : std::string();
    // Past the tip nothing is skipped: the whole subtree beyond it (a hand) rides on the tip.
    const KDL::RigidBodyInertia I_C = options.fold_branch_inertia
                                          ? inertiaHangingFrom(*child, next_on_chain, source_name)
                                          : ownInertia(*child, source_name);
    // f_tip = X_PJ: at zero position the child frame is the joint frame (URDF's convention).
    out.chain.addSegment(KDL::Segment(child->name, kdl_joint, X_PJ, I_C));
    out.link_names.push_back(child->name);

    if (joint.type == urdf::Joint::FIXED) continue;
    out.joint_names.push_back(joint.name);
    double q_min = -kInf;
    double q_max = kInf;
    double dq_max = kInf;
    double tau_max = kInf;
    if (joint.limits) {
      if (joint.type != urdf::Joint::CONTINUOUS) {
        q_min = joint.limits->lower;
        q_max = joint.limits->upper;
        if (!(q_min <= q_max)) {
          fail(source_name, "joint " + named(joint.name) + " has its lower limit above its upper");
        }
      }
      dq_max = joint.limits->velocity;
      tau_max = joint.limits->effort;
    }
    out.q_min.push_back(q_min);
    out.q_max.push_back(q_max);
    out.dq_max.push_back(dq_max);
    out.tau_max.push_back(tau_max);
  }
  return out;
}

KDL::Chain mergeFixedSegments(const KDL::Chain& chain) {
  KDL::Chain out;
  KDL::Frame X_B_prefix = KDL::Frame::Identity();  // leading fixed segments, composed
  bool open = false;                               // a moving segment is being accumulated
  std::string name;
  KDL::Joint joint;
  KDL::Frame f_tip;
  KDL::RigidBodyInertia I_tip;  // in the accumulated segment's current tip frame
  const auto close = [&] {
    if (open) out.addSegment(KDL::Segment(name, joint, f_tip, I_tip));
  };
  for (unsigned int s = 0; s < chain.getNrOfSegments(); ++s) {
    const KDL::Segment& segment = chain.getSegment(s);
    const KDL::Joint& j = segment.getJoint();
    if (j.getType() == KDL::Joint::Fixed) {
      if (!open) {
        X_B_prefix = X_B_prefix * segment.getFrameToTip();
        continue;
      }
      // Move the tip out to this segment's tip: I_new = X_new_old * I_old + I_segment.
      const KDL::Frame& F = segment.getFrameToTip();
      I_tip = F.Inverse() * I_tip + segment.getInertia();
      f_tip = f_tip * F;
      name = segment.getName();
      continue;
    }
    close();
    open = true;
    name = segment.getName();
    f_tip = segment.getFrameToTip();
    I_tip = segment.getInertia();
    const bool rotational = j.getType() == KDL::Joint::RotAxis || j.getType() == KDL::Joint::RotX ||
                            j.getType() == KDL::Joint::RotY || j.getType() == KDL::Joint::RotZ;
    if (out.getNrOfSegments() == 0) {
      // The first moving joint is stated in the frame the leading fixed segments end in; restate
      // it in the base and make f_tip relative to the base too.
      joint = KDL::Joint(j.getName(), X_B_prefix * j.JointOrigin(), X_B_prefix.M * j.JointAxis(),
                         rotational ? KDL::Joint::RotAxis : KDL::Joint::TransAxis);
      f_tip = X_B_prefix * f_tip;
    } else {
      joint = j;
    }
  }
  close();
  return out;
}

}  // namespace hil::controllers
