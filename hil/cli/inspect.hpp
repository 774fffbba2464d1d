// `hil inspect`: loads URDF fixtures, finds the arms in them, builds each arm's model and
// prints what a person checking a fixture wants to see.
#pragma once

#include <ostream>
#include <string>
#include <vector>

namespace hil::cli {

/// One arm found in a URDF: the chain from `base_link` to `tip_link`.
struct ArmChain {
  std::string prefix;  ///< "right_", "left_" or "" for a lone arm
  std::string base_link;
  std::string tip_link;
};

/// Arms in a URDF: every link named <prefix>panda_link0, with tip <prefix>hand_frame if that
/// link exists, else <prefix>panda_link8. @throws controllers::ModelError for a bad file.
[[nodiscard]] std::vector<ArmChain> findArms(const std::string& urdf_path);

/// Returns the process exit code (0 ok). @throws on bad input (message names file and link).
int inspectFixtures(const std::vector<std::string>& files, const std::string& base,
                    const std::string& tip, std::ostream& out);

}  // namespace hil::cli
