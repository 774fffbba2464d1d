// The drivers that need a vendor SDK Debian does not package (libfranka 0.9 for the FCI arm,
// SGCore for the SenseGlove), and what hil says about a device URI of theirs when it was built
// without the SDK. HIL_HAVE_FRANKA / HIL_HAVE_SGCORE come from the hil_fci / hil_senseglove
// targets (drivers/fci/CMakeLists.txt, drivers/senseglove/CMakeLists.txt), which hil::runtime
// links when CMake found the SDK.
#pragma once

namespace hil::drivers {

#ifdef HIL_HAVE_FRANKA
inline constexpr bool kFciDriverBuilt = true;
#else
inline constexpr bool kFciDriverBuilt = false;
#endif
#ifdef HIL_HAVE_SGCORE
inline constexpr bool kSenseGloveDriverBuilt = true;
#else
inline constexpr bool kSenseGloveDriverBuilt = false;
#endif

inline constexpr const char* kFciNotBuilt =
    "hil was built without libfranka, so it has no FCI arm driver (libfranka 0.9 is not in "
    "Debian: build it and configure hil with -DFranka_DIR=<its build>; README, 'What is "
    "tested where')";
inline constexpr const char* kSenseGloveNotBuilt =
    "hil was built without SGCore, so it has no SenseGlove driver (SGCore is not in Debian: "
    "configure hil with -DSGCORE_ROOT=<the SDK's Core/SGCoreCpp folder>; README, 'What is "
    "tested where')";

}  // namespace hil::drivers
